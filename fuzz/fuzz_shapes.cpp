// libFuzzer harness of the shape file reader (`--shapes`): any input is a shape set or a
// ShapeFileError; a set that reads writes back (shape_set_json) as a file that reads to the
// same set.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include <decpomdp/smorphi/shape_file.hpp>

namespace sm = decpomdp::smorphi;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sm::ShapeSet shapes;
  try {
    shapes = sm::parse_shape_set(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz");
  } catch (const sm::ShapeFileError&) {
    return 0;
  }
  if (shapes.size() == 0) std::abort();  // a file holds at least one shape
  try {
    if (!(sm::shape_set_from_json(sm::shape_set_json(shapes), "fuzz (written back)") == shapes)) std::abort();
  } catch (const sm::ShapeFileError&) {
    std::abort();  // a set written back must read
  }
  return 0;
}
