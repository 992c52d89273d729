# Compile-only checks: each concept with a type that models it and types that do not.
add_library(static_concept_checks OBJECT concepts.cpp)
target_link_libraries(static_concept_checks PRIVATE decpomdp::decpomdp decpomdp_program_options)
target_include_directories(static_concept_checks PRIVATE ${PROJECT_SOURCE_DIR}/examples)

# The readable diagnostics: each of these must fail to compile with the named message.
decpomdp_add_compile_fail_test(fail_environment_without_state SOURCE fail_environment.cpp
  EXPECT "not an Environment: missing `void state\\(std::span<float> out\\) const`")
decpomdp_add_compile_fail_test(fail_agent_without_propose SOURCE fail_agent.cpp
  EXPECT "not an Agent: missing `P propose\\(const state_type&, int action\\) const`")
decpomdp_add_compile_fail_test(fail_observation_model_const SOURCE fail_observation_model.cpp
  EXPECT "not an ObservationModel: missing `void observe")
decpomdp_add_compile_fail_test(fail_reward_spec_signature SOURCE fail_reward_spec.cpp
  EXPECT "not a RewardSpec")
decpomdp_add_compile_fail_test(fail_algorithm_without_update_type SOURCE fail_algorithm.cpp
  EXPECT "not an Algorithm: missing `using update_type")
