cmake_minimum_required(VERSION 3.22)
project(motionlab VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

# With torch OFF only the torch-free part of the library and its tests are built: that is what the
# sanitizer preset checks (LibTorch itself is not built with sanitizers).
option(MOTIONLAB_WITH_TORCH "Build the LibTorch parts (models, losses, training, the CLI)" ON)
option(MOTIONLAB_BUILD_TESTS "Build the GoogleTest executables" ON)
option(MOTIONLAB_BUILD_BENCH "Build the Google Benchmark executables" ON)
option(MOTIONLAB_SANITIZE "AddressSanitizer + UBSan" OFF)
option(MOTIONLAB_FUZZ "libFuzzer targets of the readers (clang, torch-free; the fuzz preset)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  # pch_defines,time_macros make the precompiled torch header cacheable; base_dir lets a fresh clone in
  # another folder (CI) hit the cache filled by a developer build; nohashdir does the same for the builds
  # with debug info (asan, fuzz), whose objects would otherwise be keyed by the build folder.
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env
      CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
      CCACHE_BASEDIR=${CMAKE_SOURCE_DIR} CCACHE_NOHASHDIR=true ${CCACHE_PROGRAM})
  message(STATUS "ccache: ${CCACHE_PROGRAM}")
endif()

if(MOTIONLAB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MOTIONLAB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MOTIONLAB_FUZZ needs clang (libFuzzer): cmake --preset fuzz")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage instrumentation of everything the targets link
endif()

find_package(Threads REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(simdjson REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(SQLite3 REQUIRED)
find_package(nanoflann REQUIRED)
find_package(ZLIB REQUIRED)  # Waymo range images (src/data/waymo)
if(MOTIONLAB_WITH_TORCH)
  find_package(Torch REQUIRED)
  # at::parallel_for is an inline template around `#pragma omp parallel`: code that calls it must be built
  # with OpenMP, or it silently runs on one thread.
  find_package(OpenMP REQUIRED)
endif()

# Git sha and dirty flag, regenerated at every build (only a change rewrites the header).
set(MOTIONLAB_GENERATED_DIR "${CMAKE_BINARY_DIR}/generated")
add_custom_target(motionlab_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUT=${MOTIONLAB_GENERATED_DIR}/motionlab_version.h
          -DVERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/gen_version.cmake
  BYPRODUCTS ${MOTIONLAB_GENERATED_DIR}/motionlab_version.h
  COMMENT "motionlab version header")

# The warning flags of every target (library, executable, tests, benchmarks): link motionlab_warnings.
add_library(motionlab_warnings INTERFACE)
target_compile_options(motionlab_warnings INTERFACE -Wall -Wextra -Wno-unused-parameter)

# ---- the library -------------------------------------------------------------------------------
# motionlab_lib is the library every target links. Its torch-free part (config, npy, logging, hashing,
# point files, voxels, RANSAC, ...) is the static library motionlab_core inside it, so that the core unit
# tests and the sanitizer build do not load LibTorch (0.5 s per test process) or parse its headers.
# Rule: src/core, geometry, config, data, eval, store, sweep and report are torch-free except files named *_torch.cpp;
# every other module uses torch. src/config holds the torch-free declarations of the torch components (loss
# options and presets, the penalty and model catalogues), which the experiment config reads.
file(GLOB_RECURSE MOTIONLAB_CORE_SOURCES CONFIGURE_DEPENDS src/core/*.cpp src/geometry/*.cpp src/config/*.cpp src/data/*.cpp
     src/eval/*.cpp src/store/*.cpp src/sweep/*.cpp src/report/*.cpp)
list(FILTER MOTIONLAB_CORE_SOURCES EXCLUDE REGEX ".*_torch\\.cpp$")
add_library(motionlab_core STATIC ${MOTIONLAB_CORE_SOURCES})
add_dependencies(motionlab_core motionlab_version)
target_include_directories(motionlab_core PUBLIC ${CMAKE_SOURCE_DIR}/src PRIVATE ${MOTIONLAB_GENERATED_DIR})
target_link_libraries(motionlab_core PRIVATE motionlab_warnings)
# Where an install puts the resources, relative to the executable (src/core/resources.cpp).
include(GNUInstallDirs)
file(RELATIVE_PATH MOTIONLAB_RESOURCE_REL "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_DATADIR}/motionlab")
set_source_files_properties(src/core/resources.cpp PROPERTIES COMPILE_DEFINITIONS "MOTIONLAB_RESOURCE_REL=\"${MOTIONLAB_RESOURCE_REL}\"")
target_link_libraries(motionlab_core PUBLIC yaml-cpp fmt::fmt spdlog::spdlog nlohmann_json::nlohmann_json
                      Threads::Threads simdjson::simdjson Eigen3::Eigen SQLite::SQLite3 nanoflann::nanoflann ZLIB::ZLIB)
if(MOTIONLAB_WITH_TORCH)
  # provenance.cpp reads the LibTorch version macro (torch/version.h only, no torch library).
  target_compile_definitions(motionlab_core PRIVATE MOTIONLAB_WITH_TORCH=1)
  target_include_directories(motionlab_core SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})

  file(GLOB_RECURSE MOTIONLAB_TORCH_SOURCES CONFIGURE_DEPENDS
       src/core/*_torch.cpp src/geometry/*_torch.cpp src/data/*_torch.cpp src/model/*.cpp src/loss/*.cpp
       src/train/*.cpp src/eval/*_torch.cpp src/sweep/*_torch.cpp src/store/*_torch.cpp src/report/*_torch.cpp)
  add_library(motionlab_lib STATIC ${MOTIONLAB_TORCH_SOURCES})
  target_link_libraries(motionlab_lib PRIVATE motionlab_warnings)
  target_link_libraries(motionlab_lib PUBLIC motionlab_core ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX)
  target_compile_definitions(motionlab_lib PUBLIC MOTIONLAB_WITH_TORCH=1)
  # The torch headers dominate compile time (about 19 s a file): precompile them once and reuse them in
  # every torch target (loading the 570 MB PCH still costs about 5 s a file).
  target_precompile_headers(motionlab_lib PRIVATE src/core/torch_pch.hpp)
  # Data-parallel training on CPUs: Gloo is inside LibTorch (Debian's and upstream's); its headers come
  # from libgloo-dev here. Without them `train --nproc` says so and everything else works.
  include(CheckIncludeFileCXX)
  set(CMAKE_REQUIRED_INCLUDES ${TORCH_INCLUDE_DIRS})
  check_include_file_cxx(gloo/algorithm.h MOTIONLAB_HAVE_GLOO_HEADERS)
  unset(CMAKE_REQUIRED_INCLUDES)
  if(MOTIONLAB_HAVE_GLOO_HEADERS)
    set_source_files_properties(src/train/distributed.cpp PROPERTIES
      COMPILE_DEFINITIONS "MOTIONLAB_HAVE_GLOO;USE_C10D_GLOO" SKIP_PRECOMPILE_HEADERS ON)
  else()
    message(WARNING "gloo/algorithm.h not found (Debian: libgloo-dev): `train --nproc` will be unavailable")
  endif()
  # NCCL for the GPU tensors of data-parallel training: a LibTorch with CUDA and nccl.h (pip's PyTorch: the
  # nvidia-nccl package's include folder; scripts/device-check.sh finds it). nccl_backend.cpp is compiled
  # and linked on trial first; where that fails the build goes on without NCCL (Gloo reduces everything).
  option(MOTIONLAB_NCCL "NCCL where LibTorch has CUDA and nccl.h is found" ON)
  set(MOTIONLAB_NCCL_INCLUDE_DIR "" CACHE PATH "Folder of nccl.h")
  if(MOTIONLAB_NCCL AND (TORCH_CUDA_LIBRARIES OR EXISTS "${TORCH_INSTALL_PREFIX}/lib/libtorch_cuda.so"))
    find_path(MOTIONLAB_NCCL_H nccl.h HINTS ${MOTIONLAB_NCCL_INCLUDE_DIR} ENV NCCL_HOME PATH_SUFFIXES include)
    find_library(MOTIONLAB_NCCL_LIB NAMES nccl libnccl.so.2
                 HINTS ${MOTIONLAB_NCCL_INCLUDE_DIR}/../lib ENV NCCL_HOME PATH_SUFFIXES lib)
    find_package(CUDAToolkit QUIET)
    if(MOTIONLAB_NCCL_H)
      set(nccl_includes ${MOTIONLAB_NCCL_H} ${CUDAToolkit_INCLUDE_DIRS})
      set(nccl_libs ${TORCH_LIBRARIES})
      if(MOTIONLAB_NCCL_LIB)
        list(APPEND nccl_libs ${MOTIONLAB_NCCL_LIB})
      endif()
      unset(MOTIONLAB_NCCL_WORKS CACHE)  # tried at every configure: a failed try is not remembered
      try_compile(MOTIONLAB_NCCL_WORKS ${CMAKE_BINARY_DIR}/nccl-check
        SOURCES ${CMAKE_SOURCE_DIR}/src/train/nccl_backend.cpp ${CMAKE_SOURCE_DIR}/cmake/nccl_check.cpp
        CMAKE_FLAGS "-DINCLUDE_DIRECTORIES=${CMAKE_SOURCE_DIR}/src;${nccl_includes}"
        COMPILE_DEFINITIONS -DMOTIONLAB_HAVE_NCCL -DUSE_C10D_NCCL
        LINK_LIBRARIES ${nccl_libs}
        CXX_STANDARD 17
        OUTPUT_VARIABLE nccl_out)
      file(WRITE ${CMAKE_BINARY_DIR}/nccl-check.log "${nccl_out}")
      if(MOTIONLAB_NCCL_WORKS)
        set_source_files_properties(src/train/nccl_backend.cpp PROPERTIES
          COMPILE_DEFINITIONS "MOTIONLAB_HAVE_NCCL;USE_C10D_NCCL" INCLUDE_DIRECTORIES "${nccl_includes}"
          SKIP_PRECOMPILE_HEADERS ON)
        if(MOTIONLAB_NCCL_LIB)
          target_link_libraries(motionlab_lib PUBLIC ${MOTIONLAB_NCCL_LIB})
        endif()
        message(STATUS "NCCL: on (${MOTIONLAB_NCCL_H})")
      else()
        message(WARNING "NCCL: the trial build of src/train/nccl_backend.cpp failed (${CMAKE_BINARY_DIR}/nccl-check.log); "
                        "data-parallel GPU training reduces through Gloo")
      endif()
    else()
      message(STATUS "NCCL: off (nccl.h not found; set MOTIONLAB_NCCL_INCLUDE_DIR)")
    endif()
  endif()
else()
  add_library(motionlab_lib INTERFACE)
  target_link_libraries(motionlab_lib INTERFACE motionlab_core)
endif()

# ---- the executables ---------------------------------------------------------------------------
# `motionlab` is torch-free: it parses every command (the parsers are torch-free files) and runs those that
# need no tensors itself, in about a millisecond; a torch command (train, eval RUN_DIR, loss, model) runs in
# motionlab-torch beside it by exec (src/cli/runtime_front.cpp). motionlab-torch is the whole CLI with
# LibTorch and can be called directly. The files shared by both are one object library; the two
# definitions of cli/runtime.hpp and cli/torch_commands.hpp are runtime_front.cpp and the *_torch.cpp files.
if(MOTIONLAB_WITH_TORCH)
  file(GLOB MOTIONLAB_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.cpp)
  set(MOTIONLAB_CLI_TORCH_SOURCES ${MOTIONLAB_CLI_SOURCES})
  list(FILTER MOTIONLAB_CLI_TORCH_SOURCES INCLUDE REGEX ".*_torch\\.cpp$")
  list(FILTER MOTIONLAB_CLI_SOURCES EXCLUDE REGEX ".*_(torch|front)\\.cpp$")
  add_library(motionlab_cli OBJECT ${MOTIONLAB_CLI_SOURCES})
  target_link_libraries(motionlab_cli PUBLIC motionlab_core CLI11::CLI11 PRIVATE motionlab_warnings)

  add_executable(motionlab-torch ${MOTIONLAB_CLI_TORCH_SOURCES})
  target_link_libraries(motionlab-torch PRIVATE motionlab_cli motionlab_lib motionlab_warnings)
  target_precompile_headers(motionlab-torch REUSE_FROM motionlab_lib)

  add_executable(motionlab src/cli/runtime_front.cpp)
  target_link_libraries(motionlab PRIVATE motionlab_cli motionlab_warnings)
  # What motionlab-torch would say in --version, known from the build where LibTorch has no CUDA.
  set(build_cuda 0)
  if(TORCH_CUDA_LIBRARIES OR EXISTS "${TORCH_INSTALL_PREFIX}/lib/libtorch_cuda.so")
    set(build_cuda 1)
  endif()
  set(build_gloo 0)
  if(MOTIONLAB_HAVE_GLOO_HEADERS)
    set(build_gloo 1)
  endif()
  set(build_nccl 0)
  if(MOTIONLAB_NCCL_WORKS)
    set(build_nccl 1)
  endif()
  target_compile_definitions(motionlab PRIVATE MOTIONLAB_BUILD_CUDA=${build_cuda} MOTIONLAB_BUILD_GLOO=${build_gloo}
                             MOTIONLAB_BUILD_NCCL=${build_nccl})
  add_dependencies(motionlab motionlab-torch)  # a build of `motionlab` is a build of both
endif()

# ---- resources and install -----------------------------------------------------------------------
# The binary finds experiments/, sweeps/ and data/splits/ in share/motionlab beside it (src/core/resources.hpp):
# `cmake --install` puts them in <prefix>/share/motionlab next to <prefix>/bin/motionlab, and the build
# tree stages <build>/share/motionlab as links to the source folders, so that edits show at once.
if(MOTIONLAB_WITH_TORCH)
  set(stage "${CMAKE_BINARY_DIR}/share/motionlab")
  file(MAKE_DIRECTORY "${stage}/data")
  foreach(d experiments sweeps data/splits)
    file(REMOVE "${stage}/${d}")
    file(CREATE_LINK "${CMAKE_SOURCE_DIR}/${d}" "${stage}/${d}" SYMBOLIC)
  endforeach()
  install(TARGETS motionlab motionlab-torch RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY experiments sweeps DESTINATION ${CMAKE_INSTALL_DATADIR}/motionlab)
  install(DIRECTORY data/splits DESTINATION ${CMAKE_INSTALL_DATADIR}/motionlab/data)
  install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
  install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
endif()

# ---- tests and benchmarks ----------------------------------------------------------------------
if(MOTIONLAB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MOTIONLAB_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
