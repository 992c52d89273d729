# A project outside the tree that uses the installed package.
cmake_minimum_required(VERSION 3.20)
project(decpomdp_consumer LANGUAGES CXX)
find_package(decpomdp 0.1 REQUIRED)
# The package names the installed Smorphi maps.
if(NOT EXISTS "${decpomdp_SMORPHI_MAPS_DIR}/train/13_1.map")
  message(FATAL_ERROR "decpomdp_SMORPHI_MAPS_DIR (${decpomdp_SMORPHI_MAPS_DIR}) holds no train/13_1.map")
endif()
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE decpomdp::decpomdp decpomdp::smorphi)
