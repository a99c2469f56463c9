prefmarl_add_test(test_nn SOURCES
  gradcheck_test.cpp
  episode_batch_test.cpp
  product_test.cpp
  parallel_test.cpp
  recurrent_test.cpp
  optim_test.cpp
  io_test.cpp
  bf16_test.cpp
  LIBRARIES prefmarl::nn)
# Its own program: it replaces malloc to count allocations, which must not disturb other tests.
# Not in a sanitizer build: AddressSanitizer owns malloc there (scripts/sanitize.sh).
if(NOT PREFMARL_SANITIZERS)
  prefmarl_add_test(test_nn_allocation SOURCES allocation_test.cpp LIBRARIES prefmarl::nn)
endif()
