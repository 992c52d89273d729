// Must not compile: shows the diagnostic for an algorithm without update_type.
#include "models.hpp"
static_assert(decpomdp::explain_algorithm<models::AlgorithmWithoutUpdateType, models::GoodEnv>());
int main() {}
