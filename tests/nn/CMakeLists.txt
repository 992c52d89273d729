# Header-only, as users get the library: the float networks are instantiated here.
decpomdp_add_tests(nn_tests HEADER_ONLY
  SOURCES test_gradients.cpp test_adam.cpp test_categorical.cpp test_init.cpp test_serialize.cpp)
# Replaces the global allocation functions to count them, so it is an executable of its own.
# AddressSanitizer replaces them too (and pairs its own nothrow new with our delete), so the
# count is only taken in builds without it.
if(NOT DECPOMDP_SANITIZE)
  decpomdp_add_tests(nn_allocation_tests SOURCES test_no_allocation.cpp)
endif()
