# The Smorphi plugin: a header-only target on top of decpomdp, its maps and the `smorphi` program.
add_library(decpomdp_smorphi INTERFACE)
add_library(decpomdp::smorphi ALIAS decpomdp_smorphi)
set_target_properties(decpomdp_smorphi PROPERTIES EXPORT_NAME smorphi)
target_include_directories(decpomdp_smorphi INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(decpomdp_smorphi INTERFACE decpomdp::decpomdp)

install(TARGETS decpomdp_smorphi EXPORT decpomdpTargets)
install(DIRECTORY include/decpomdp/smorphi DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/decpomdp)

# The shipped maps (MovingAI files): training, unseen test and comparison maps.
set(DECPOMDP_SMORPHI_MAPS_DIR ${CMAKE_CURRENT_SOURCE_DIR}/maps CACHE INTERNAL "Source folder of the shipped Smorphi maps")
install(DIRECTORY maps/ DESTINATION ${CMAKE_INSTALL_DATADIR}/decpomdp/smorphi/maps)
# The shipped shape sets (smorphi-shapes/1 files): the paper's O/I robot and the tetrominoes.
install(DIRECTORY shapes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/decpomdp/smorphi/shapes)

# The `smorphi` program: one source file per subcommand.
if(DECPOMDP_BUILD_TOOLS)
  find_package(CLI11 2.1 REQUIRED)
  add_executable(smorphi
    tools/main.cpp
    tools/maps_command.cpp
    tools/eval_command.cpp
    tools/render_command.cpp
    tools/replay_command.cpp)
  target_link_libraries(smorphi PRIVATE decpomdp::smorphi decpomdp_program_options CLI11::CLI11
    $<TARGET_NAME_IF_EXISTS:decpomdp::mpi>)
  install(TARGETS smorphi)
endif()

# Training front ends of the `smorphi` program.
if(DECPOMDP_BUILD_TOOLS)
  target_sources(smorphi PRIVATE tools/train_command.cpp tools/compare_command.cpp)
  # An installed program finds the installed maps relative to itself (the prefix may move).
  file(RELATIVE_PATH _installed_maps ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/decpomdp/smorphi/maps)
  target_compile_definitions(smorphi PRIVATE DECPOMDP_SMORPHI_MAPS="${DECPOMDP_SMORPHI_MAPS_DIR}"
    DECPOMDP_SMORPHI_INSTALLED_MAPS="${_installed_maps}")
endif()
