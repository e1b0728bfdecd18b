# libFuzzer targets, one per reader of outside files (cmake --preset fuzz; README "Fuzzing"). Each CTest
# entry is a short smoke run from the seed corpus; a long run is
#   build/fuzz/tests/fuzz/fuzz_npy -runs=1000000 -timeout=1 build/fuzz/corpus/npy tests/fuzz/corpus/npy
set(MOTIONLAB_FUZZ_SECONDS 8 CACHE STRING "Seconds of each fuzz target's CTest smoke run")
set(MOTIONLAB_FUZZ_TARGETS pcd_bin npy torch_zip config_yaml sweep_spec cache_entry nuscenes_tables eval_export waymo_frame)
foreach(t IN LISTS MOTIONLAB_FUZZ_TARGETS)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_include_directories(fuzz_${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(fuzz_${t} PRIVATE motionlab_core motionlab_warnings)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${t} PRIVATE MOTIONLAB_FUZZ_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/corpus")
  # New inputs go into the build tree's corpus (first folder); the seeds in the source tree stay as they are.
  set(work "${CMAKE_BINARY_DIR}/corpus/${t}")
  add_test(NAME Fuzz.${t}
           COMMAND sh -c "mkdir -p '${work}' '${CMAKE_BINARY_DIR}/findings' && exec '$<TARGET_FILE:fuzz_${t}>' -max_total_time=${MOTIONLAB_FUZZ_SECONDS} -timeout=1 -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix='${CMAKE_BINARY_DIR}/findings/${t}-' '${work}' '${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}'")
  set_tests_properties(Fuzz.${t} PROPERTIES LABELS fuzz TIMEOUT 120)
endforeach()
