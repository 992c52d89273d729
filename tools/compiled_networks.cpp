// The float networks of this project's programs, compiled once (see
// include/decpomdp/nn/instances.hpp; CMake target decpomdp::networks).
#include <decpomdp/nn/compile_networks.hpp>
