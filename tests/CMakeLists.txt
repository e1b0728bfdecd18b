find_package(GTest REQUIRED)
include(GoogleTest)

# Test data (tests/data, README there). Archives `tests/data/<dir>/<name>.tar.xz` are unpacked into
# <build>/test-data/<dir>/ when CMake configures (again when an archive changes).
set(MOTIONLAB_TEST_DATA_UNPACKED "${CMAKE_BINARY_DIR}/test-data")
file(GLOB_RECURSE MOTIONLAB_TEST_ARCHIVES "${CMAKE_CURRENT_SOURCE_DIR}/data/*.tar.xz")
foreach(archive ${MOTIONLAB_TEST_ARCHIVES})
  file(RELATIVE_PATH rel "${CMAKE_CURRENT_SOURCE_DIR}/data" "${archive}")
  get_filename_component(rel_dir "${rel}" DIRECTORY)
  set(dest "${MOTIONLAB_TEST_DATA_UNPACKED}/${rel_dir}")
  string(MAKE_C_IDENTIFIER "${rel}" stamp_name)
  set(stamp "${MOTIONLAB_TEST_DATA_UNPACKED}/.${stamp_name}.stamp")
  file(SHA256 "${archive}" archive_hash)
  set(old_hash "")
  if(EXISTS "${stamp}")
    file(READ "${stamp}" old_hash)
  endif()
  if(NOT old_hash STREQUAL archive_hash)
    message(STATUS "test data: unpacking ${rel} into ${dest}")
    # Into a fresh folder first, then each top entry replaces its old copy whole.
    set(scratch "${MOTIONLAB_TEST_DATA_UNPACKED}/.unpack-${stamp_name}")
    file(REMOVE_RECURSE "${scratch}")
    file(ARCHIVE_EXTRACT INPUT "${archive}" DESTINATION "${scratch}")
    file(GLOB entries RELATIVE "${scratch}" "${scratch}/*")
    file(MAKE_DIRECTORY "${dest}")
    foreach(entry ${entries})
      file(REMOVE_RECURSE "${dest}/${entry}")
      file(RENAME "${scratch}/${entry}" "${dest}/${entry}")
    endforeach()
    file(REMOVE_RECURSE "${scratch}")
    file(WRITE "${stamp}" "${archive_hash}")
  endif()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${archive}")
endforeach()

# Test helper library: subprocess runner, temp dirs, paths.
add_library(motionlab_testing STATIC support/testing.cpp)
target_include_directories(motionlab_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(motionlab_testing PUBLIC motionlab_core GTest::gtest motionlab_warnings)
target_compile_definitions(motionlab_testing PUBLIC
  MOTIONLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  MOTIONLAB_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  MOTIONLAB_TEST_DATA_UNPACKED="${MOTIONLAB_TEST_DATA_UNPACKED}"
  MOTIONLAB_FIXTURE_DIR="${CMAKE_BINARY_DIR}/test-fixtures"
  MOTIONLAB_BIN="$<$<BOOL:${MOTIONLAB_WITH_TORCH}>:$<TARGET_FILE:motionlab>>")

# Fast unit tests of the torch-free core (these also run under the asan preset).
file(GLOB CORE_TESTS CONFIGURE_DEPENDS unit/test_*.cpp)
list(FILTER CORE_TESTS EXCLUDE REGEX ".*_torch\\.cpp$")
add_executable(motionlab_unit_tests ${CORE_TESTS})
target_link_libraries(motionlab_unit_tests PRIVATE motionlab_testing GTest::gtest_main)

gtest_discover_tests(motionlab_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The source tree's shape: file and function sizes, and no include that runs upward (docs/extending.md).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME Structure.LayersAndSizes COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/structure/check_structure.py ${CMAKE_SOURCE_DIR})
  set_tests_properties(Structure.LayersAndSizes PROPERTIES LABELS unit TIMEOUT 60)
  # scripts/cpu_hours.py (the CPU hours of a sweep, docs/findings.md): standard library only.
  add_test(NAME Scripts.CpuHours COMMAND ${Python3_EXECUTABLE} -m unittest -v test_cpu_hours
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/scripts)
  set_tests_properties(Scripts.CpuHours PROPERTIES LABELS unit TIMEOUT 60)
endif()

if(MOTIONLAB_WITH_TORCH)
  file(GLOB TORCH_TESTS CONFIGURE_DEPENDS unit/test_*_torch.cpp)
  add_executable(motionlab_torch_tests ${TORCH_TESTS})
  target_link_libraries(motionlab_torch_tests PRIVATE motionlab_lib motionlab_testing GTest::gtest_main)
  motionlab_reuse_torch_pch(motionlab_torch_tests)
  gtest_discover_tests(motionlab_torch_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

  # Tests of the motionlab executable as a user runs it: exit codes, stderr, files written.
  file(GLOB CLI_TESTS CONFIGURE_DEPENDS cli/test_*.cpp)
  add_executable(motionlab_cli_tests ${CLI_TESTS})
  target_link_libraries(motionlab_cli_tests PRIVATE motionlab_testing GTest::gtest_main)
  add_dependencies(motionlab_cli_tests motionlab)
  gtest_discover_tests(motionlab_cli_tests PROPERTIES LABELS cli DISCOVERY_TIMEOUT 60)

  # The installed copy runs with the source and build trees out of reach (tests/install/test_install.sh).
  add_test(NAME Install.InstalledCopyRunsWithoutTheSourceTree
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
  set_tests_properties(Install.InstalledCopyRunsWithoutTheSourceTree PROPERTIES LABELS cli TIMEOUT 600)

  # The Python module as a PyTorch user calls it (tests/python); skipped with the reason where it is not built.
  if(MOTIONLAB_PYTHON_MODULE)
    add_test(NAME Python.Module COMMAND ${MOTIONLAB_PYTHON_EXECUTABLE} -m unittest -v test_module
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set_tests_properties(Python.Module PROPERTIES LABELS unit TIMEOUT 600 ENVIRONMENT
      "PYTHONPATH=${MOTIONLAB_PYTHON_MODULE};MOTIONLAB_BIN=$<TARGET_FILE:motionlab>;MOTIONLAB_GOLDEN=${CMAKE_CURRENT_SOURCE_DIR}/data/golden/reference-seed0;OMP_NUM_THREADS=2")
  elseif(MOTIONLAB_PYTHON)
    add_test(NAME Python.Module COMMAND sh -c "echo 'Python module not built: ${MOTIONLAB_PYTHON_OFF}'; exit 77")
    set_tests_properties(Python.Module PROPERTIES LABELS unit SKIP_RETURN_CODE 77)
  endif()

  # The .deb and the CMake package: a consumer project built against the unpacked package (tests/install).
  add_test(NAME Install.DebianPackageAndCMakePackage
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/test_package.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR} ${MOTIONLAB_PYTHON_EXECUTABLE})
  set_tests_properties(Install.DebianPackageAndCMakePackage PROPERTIES LABELS cli TIMEOUT 900)

  if(MOTIONLAB_BUILD_BENCH)
    find_package(benchmark REQUIRED)
    file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS bench/bench_*.cpp)
    foreach(src ${BENCH_SOURCES})
      get_filename_component(name ${src} NAME_WE)
      add_executable(${name} ${src})
      target_link_libraries(${name} PRIVATE motionlab_lib motionlab_testing benchmark::benchmark)
      motionlab_reuse_torch_pch(${name})
    endforeach()
  endif()
endif()
