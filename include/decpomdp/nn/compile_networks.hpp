/// @file nn/compile_networks.hpp
/// @brief Compiles the float networks of a program built with `DECPOMDP_COMPILED_NETWORKS`
/// (see nn/instances.hpp): include it in exactly one source file, before any other header
/// of the library.
#pragma once

#ifdef DECPOMDP_NN_INSTANCES_INCLUDED
#error "<decpomdp/nn/compile_networks.hpp> must come before every other decpomdp header of its source file"
#endif
/// @brief Makes the network headers define their float instantiations in this file.
#define DECPOMDP_COMPILING_NETWORKS 1
#include "decpomdp/nn.hpp"
