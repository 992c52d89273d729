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
decpomdp_add_compile_fail_test(fail_compile_networks_order SOURCE fail_compile_networks_order.cpp
  EXPECT "compile_networks.hpp> must come before every other decpomdp header")

# The programs' float networks come from decpomdp::networks, not from each file.
if(DECPOMDP_COMPILED_NETWORKS AND DECPOMDP_BUILD_EXAMPLES AND CMAKE_NM)
  add_test(NAME static:networks_compiled_once
    COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIBRARY=$<TARGET_FILE:decpomdp_networks>
      "-DOBJECT=$<TARGET_OBJECTS:custom_algorithm>" -P ${CMAKE_CURRENT_SOURCE_DIR}/networks_compiled_once.cmake)
endif()
