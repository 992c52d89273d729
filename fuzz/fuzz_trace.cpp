// libFuzzer harness of the trace reader (`smorphi render`): any input is a trace or a
// TraceError; a trace's cells lie on its map; what is read writes back (write_trace) as a
// trace that reads again and writes back to the same text.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include <decpomdp/smorphi/trace.hpp>

namespace sm = decpomdp::smorphi;

namespace {

std::string written(const sm::Trace& trace) {
  std::ostringstream out;
  sm::write_trace(out, trace);
  return out.str();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  sm::Trace trace;
  try {
    trace = sm::parse_trace(in, "fuzz");
  } catch (const sm::TraceError&) {
    return 0;
  }
  const auto on_map = [&](const sm::Cell& c) { return c.x >= 0 && c.y >= 0 && c.x < trace.width && c.y < trace.height; };
  for (const auto& robot : trace.reset.robots) {
    for (const auto& c : robot.cells) {
      if (!on_map(c)) std::abort();
    }
  }
  if (static_cast<std::size_t>(trace.end_steps) != trace.steps.size()) std::abort();
  const std::string text = written(trace);
  std::istringstream again(text);
  try {
    if (written(sm::parse_trace(again, "fuzz (written back)")) != text) std::abort();
  } catch (const sm::TraceError&) {
    std::abort();  // a trace written back must read
  }
  return 0;
}
