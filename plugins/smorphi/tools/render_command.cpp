// smorphi render --trace FILE --out FILE.svg
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include <decpomdp/atomic_file.hpp>
#include <decpomdp/smorphi/render.hpp>
#include <decpomdp/smorphi/trace.hpp>

#include "commands.hpp"

namespace smorphi_cli {
namespace {

namespace sm = decpomdp::smorphi;

struct RenderOptions {
  std::string trace;
  std::string out;
};

void run_render(const RenderOptions& o) {
  const sm::Trace trace = sm::load_trace(o.trace);
  try {
    decpomdp::io::write_text_atomically(o.out, sm::render_svg(trace));
  } catch (const std::runtime_error& e) {
    throw UsageError(std::string("--out: ") + e.what());
  }
  std::cout << "wrote " << o.out << "\n";
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* c = app.add_subcommand(
      "render", "Draw an episode trace as SVG: map, covered cells, each robot's path in its own colour, obstacles");
  c->add_option("--trace", o->trace, "The trace (JSON Lines, from smorphi eval --trace)")->required();
  c->add_option("--out", o->out, "The SVG file to write")->required();
  c->callback([o] { run_render(*o); });
}

}  // namespace smorphi_cli
