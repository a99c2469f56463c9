# One conformance suite per interface (environment_conformance_test.cpp, evaluator_..., ...), each
# run over every registered component of its interface. Every *_test.cpp here joins one program.
file(GLOB conformance_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp")
prefmarl_add_test(test_conformance SOURCES ${conformance_sources} LIBRARIES prefmarl::nn)
