/// @file nn/instances.hpp
/// @brief Compiling the float networks once per program instead of in every source file.
///
/// The library is header-only: every source file that trains or runs a network instantiates
/// the float passes (initialisation, forward, backward, the blocked products, Adam), and
/// that is most of the time a file that only includes <decpomdp/mappo.hpp> takes to compile.
/// A program can compile them once instead:
/// - define `DECPOMDP_COMPILED_NETWORKS` for every source file of the program (the headers
///   then declare those instantiations `extern`), and
/// - include <decpomdp/nn/compile_networks.hpp> in exactly one of them, before any other
///   header of the library (that file then compiles them).
///
/// In this project's CMake build, linking the `decpomdp::networks` library does both. Other
/// instantiations (double networks, other algorithms' templates) are untouched.
#pragma once

/// @brief Set once a network header is included (compile_networks.hpp must come first).
#define DECPOMDP_NN_INSTANCES_INCLUDED 1

// DECPOMDP_NN_FLOAT_INSTANCE prefixes the float instantiations listed at the end of each
// network header: explicit instantiation definitions in the file that compiles them,
// declarations everywhere else, absent (header-only) without DECPOMDP_COMPILED_NETWORKS.
#if defined(DECPOMDP_COMPILING_NETWORKS)
#define DECPOMDP_NN_FLOAT_INSTANCE template
#elif defined(DECPOMDP_COMPILED_NETWORKS)
#define DECPOMDP_NN_FLOAT_INSTANCE extern template
#endif
