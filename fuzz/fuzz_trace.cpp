// libFuzzer harness of the trace reader (`smorphi render`): any input is a trace or a
// TraceError, and a trace's cells lie on its map.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include <decpomdp/smorphi/trace.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const decpomdp::smorphi::Trace trace = decpomdp::smorphi::parse_trace(in, "fuzz");
    const auto on_map = [&](const decpomdp::smorphi::Cell& c) {
      return c.x >= 0 && c.y >= 0 && c.x < trace.width && c.y < trace.height;
    };
    for (const auto& robot : trace.reset.robots) {
      for (const auto& c : robot.cells) {
        if (!on_map(c)) std::abort();
      }
    }
    if (static_cast<std::size_t>(trace.end_steps) != trace.steps.size()) std::abort();
  } catch (const decpomdp::smorphi::TraceError&) {
  }
  return 0;
}
