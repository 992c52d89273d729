// <decpomdp/nn/compile_networks.hpp> after another header of the library would leave the
// float networks declared `extern` and never defined: it must not compile.
#include <decpomdp/nn/gemm.hpp>
#include <decpomdp/nn/compile_networks.hpp>

int main() { return 0; }
