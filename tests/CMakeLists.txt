find_package(GTest REQUIRED)
include(GoogleTest)

set(MOTIONLAB_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "The shared/ folder (golden data, fixtures)")

# Test helper library: subprocess runner, temp dirs, paths.
add_library(motionlab_testing STATIC support/testing.cpp)
target_include_directories(motionlab_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(motionlab_testing PUBLIC motionlab_core GTest::gtest)
target_compile_definitions(motionlab_testing PUBLIC
  MOTIONLAB_SHARED_DIR="${MOTIONLAB_SHARED_DIR}"
  MOTIONLAB_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  MOTIONLAB_FIXTURE_DIR="${CMAKE_BINARY_DIR}/test-fixtures"
  MOTIONLAB_BIN="$<$<BOOL:${MOTIONLAB_WITH_TORCH}>:$<TARGET_FILE:motionlab>>")

# Fast unit tests of the torch-free core (these also run under the asan preset).
file(GLOB CORE_TESTS CONFIGURE_DEPENDS unit/test_*.cpp)
list(FILTER CORE_TESTS EXCLUDE REGEX ".*_torch\\.cpp$")
add_executable(motionlab_unit_tests ${CORE_TESTS})
target_link_libraries(motionlab_unit_tests PRIVATE motionlab_testing GTest::gtest_main)

gtest_discover_tests(motionlab_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

if(MOTIONLAB_WITH_TORCH)
  file(GLOB TORCH_TESTS CONFIGURE_DEPENDS unit/test_*_torch.cpp)
  add_executable(motionlab_torch_tests ${TORCH_TESTS})
  target_link_libraries(motionlab_torch_tests PRIVATE motionlab_lib motionlab_testing GTest::gtest_main)
  target_precompile_headers(motionlab_torch_tests REUSE_FROM motionlab_lib)
  gtest_discover_tests(motionlab_torch_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

  # Tests of the motionlab executable as a user runs it: exit codes, stderr, files written.
  file(GLOB CLI_TESTS CONFIGURE_DEPENDS cli/test_*.cpp)
  add_executable(motionlab_cli_tests ${CLI_TESTS})
  target_link_libraries(motionlab_cli_tests PRIVATE motionlab_testing GTest::gtest_main)
  add_dependencies(motionlab_cli_tests motionlab)
  gtest_discover_tests(motionlab_cli_tests PROPERTIES LABELS cli DISCOVERY_TIMEOUT 60)

  if(MOTIONLAB_BUILD_BENCH)
    find_package(benchmark REQUIRED)
    file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS bench/bench_*.cpp)
    foreach(src ${BENCH_SOURCES})
      get_filename_component(name ${src} NAME_WE)
      add_executable(${name} ${src})
      target_link_libraries(${name} PRIVATE motionlab_lib motionlab_testing benchmark::benchmark)
      target_compile_options(${name} PRIVATE -Wall -Wextra -Wno-unused-parameter)
      target_precompile_headers(${name} REUSE_FROM motionlab_lib)
    endforeach()
  endif()
endif()
