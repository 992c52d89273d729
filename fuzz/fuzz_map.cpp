// libFuzzer harness of the MovingAI map reader: any input is a grid or a MapError, and a grid
// writes back to text that reads to the same grid.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include <decpomdp/smorphi/grid.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const decpomdp::smorphi::Grid grid = decpomdp::smorphi::parse_map(text, "fuzz");
    const std::string written = decpomdp::smorphi::format_map(grid);
    if (decpomdp::smorphi::format_map(decpomdp::smorphi::parse_map(written, "written")) != written) std::abort();
  } catch (const decpomdp::smorphi::MapError&) {
  }
  return 0;
}
