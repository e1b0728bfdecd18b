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

include(GNUInstallDirs)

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
# Position-independent (-fPIC): the static libraries also link into the Python module (a shared object)
# and into other projects' shared libraries through the CMake package.
set_target_properties(motionlab_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_dependencies(motionlab_core motionlab_version)
target_include_directories(motionlab_core PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/src> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/motionlab>
                           PRIVATE ${MOTIONLAB_GENERATED_DIR})
target_link_libraries(motionlab_core PRIVATE motionlab_warnings)
# Where an install puts the resources, relative to the executable (src/core/resources.cpp).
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
  set_target_properties(motionlab_lib PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(motionlab_lib PRIVATE motionlab_warnings)
  target_link_libraries(motionlab_lib PUBLIC motionlab_core ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX)
  target_compile_definitions(motionlab_lib PUBLIC MOTIONLAB_WITH_TORCH=1)
  # The torch headers dominate compile time (about 19 s a file): precompile them once and reuse them in
  # every torch target (loading the 570 MB PCH still costs about 5 s a file).
  target_precompile_headers(motionlab_lib PRIVATE src/core/torch_pch.hpp)
  # A target that reuses the PCH must compile with the library's flags (-fPIC; an executable is PIE by
  # default, and GCC ignores a PCH built with other code-model flags: -Winvalid-pch).
  function(motionlab_reuse_torch_pch target)
    target_precompile_headers(${target} REUSE_FROM motionlab_lib)
    target_compile_options(${target} PRIVATE -fPIC)
  endfunction()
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
  motionlab_reuse_torch_pch(motionlab-torch)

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

# ---- the Python module -----------------------------------------------------------------------------
# `import motionlab`: the losses from PyTorch (src/python/module.cpp, docs/python.md), built against Debian's
# python3-torch (the same LibTorch as this build) and pybind11-dev. Without them the build goes on and says
# which package is missing (scripts/setup.sh installs both).
option(MOTIONLAB_PYTHON "Build the Python loss module where python3-torch and pybind11-dev are there" ON)
set(MOTIONLAB_PYTHON_EXECUTABLE "/usr/bin/python3" CACHE FILEPATH "The Python whose torch the module is built for")
set(MOTIONLAB_PYTHON_MODULE "" CACHE INTERNAL "")
set(MOTIONLAB_PYTHON_OFF "" CACHE INTERNAL "")
if(MOTIONLAB_WITH_TORCH AND MOTIONLAB_PYTHON)
  execute_process(COMMAND ${MOTIONLAB_PYTHON_EXECUTABLE} -c
    "import torch, sysconfig; print(torch.__version__); print(sysconfig.get_paths()['include']); print(sysconfig.get_config_var('EXT_SUFFIX')); print(torch._C._PYBIND11_COMPILER_TYPE); print(torch._C._PYBIND11_STDLIB); print(torch._C._PYBIND11_BUILD_ABI); print(torch.__path__[0])"
    OUTPUT_VARIABLE py_out ERROR_QUIET RESULT_VARIABLE py_rc OUTPUT_STRIP_TRAILING_WHITESPACE)
  # pybind11's own CMake package would look for a Python of its own (a pyenv shim, say): its headers suffice.
  find_path(MOTIONLAB_PYBIND11_INCLUDE pybind11/pybind11.h NO_CACHE)
  find_path(MOTIONLAB_TORCH_EXTENSION_H torch/extension.h HINTS ${TORCH_INCLUDE_DIRS} NO_CACHE)
  if(NOT py_rc EQUAL 0)
    set(MOTIONLAB_PYTHON_OFF "${MOTIONLAB_PYTHON_EXECUTABLE} cannot import torch (Debian: python3-torch)" CACHE INTERNAL "")
  elseif(NOT MOTIONLAB_PYBIND11_INCLUDE)
    set(MOTIONLAB_PYTHON_OFF "pybind11/pybind11.h not found (Debian: pybind11-dev)" CACHE INTERNAL "")
  else()
    string(REPLACE "\n" ";" py_out "${py_out}")
    list(GET py_out 0 py_torch_version)
    list(GET py_out 1 py_include)
    list(GET py_out 2 py_suffix)
    list(GET py_out 3 py_compiler)
    list(GET py_out 4 py_stdlib)
    list(GET py_out 5 py_abi)
    list(GET py_out 6 py_torch_dir)
    string(REGEX MATCH "^[0-9]+\\.[0-9]+" py_torch_minor "${py_torch_version}")
    string(REGEX MATCH "^[0-9]+\\.[0-9]+" torch_minor "${Torch_VERSION}")
    find_library(MOTIONLAB_TORCH_PYTHON_LIB torch_python HINTS ${py_torch_dir}/lib ${TORCH_INSTALL_PREFIX}/lib NO_CACHE)
    if(NOT py_torch_minor STREQUAL torch_minor)
      set(MOTIONLAB_PYTHON_OFF "the Python's torch is ${py_torch_version}, this build's LibTorch ${Torch_VERSION}" CACHE INTERNAL "")
    elseif(NOT MOTIONLAB_TORCH_PYTHON_LIB OR NOT MOTIONLAB_TORCH_EXTENSION_H)
      set(MOTIONLAB_PYTHON_OFF "libtorch_python or torch/extension.h not found (Debian: python3-torch, libtorch-dev)" CACHE INTERNAL "")
    else()
      add_library(motionlab_python MODULE src/python/module.cpp)
      set_target_properties(motionlab_python PROPERTIES PREFIX "" OUTPUT_NAME motionlab SUFFIX "${py_suffix}"
                            LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/python" CXX_VISIBILITY_PRESET hidden)
      target_include_directories(motionlab_python SYSTEM PRIVATE ${py_include} ${MOTIONLAB_PYBIND11_INCLUDE})
      # The pybind11 ABI tags of the torch it loads into (as torch.utils.cpp_extension sets them).
      target_compile_definitions(motionlab_python PRIVATE TORCH_API_INCLUDE_EXTENSION_H TORCH_EXTENSION_NAME=motionlab
        PYBIND11_COMPILER_TYPE="${py_compiler}" PYBIND11_STDLIB="${py_stdlib}" PYBIND11_BUILD_ABI="${py_abi}"
        MOTIONLAB_PY_VERSION="${PROJECT_VERSION}")
      target_link_libraries(motionlab_python PRIVATE motionlab_lib ${MOTIONLAB_TORCH_PYTHON_LIB} motionlab_warnings)
      target_link_options(motionlab_python PRIVATE -Wl,--exclude-libs,ALL)
      set(MOTIONLAB_PYTHON_MODULE "${CMAKE_BINARY_DIR}/python" CACHE INTERNAL "")
      message(STATUS "Python module: on (${MOTIONLAB_PYTHON_EXECUTABLE}, torch ${py_torch_version})")
    endif()
  endif()
  if(MOTIONLAB_PYTHON_OFF)
    message(STATUS "Python module: off (${MOTIONLAB_PYTHON_OFF})")
  endif()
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
  if(MOTIONLAB_PYTHON_MODULE)
    # Debian's path for modules of every Python 3 (on sys.path for a /usr prefix; PYTHONPATH elsewhere).
    install(TARGETS motionlab_python LIBRARY DESTINATION lib/python3/dist-packages)
  endif()

  # The CMake package: find_package(motionlab) gives motionlab::core (torch-free: configs, the results
  # store, data, evaluation, sweeps, reports) and motionlab::torch (losses, models, training; LibTorch),
  # with motionlab::losses, motionlab::config and motionlab::store as names for what they hold
  # (cmake/motionlabConfig.cmake.in; docs/packaging.md).
  set_target_properties(motionlab_core PROPERTIES EXPORT_NAME core)
  set_target_properties(motionlab_lib PROPERTIES EXPORT_NAME torch)
  set_target_properties(motionlab_warnings PROPERTIES EXPORT_NAME warnings)
  install(TARGETS motionlab_core motionlab_lib motionlab_warnings EXPORT motionlabTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY src/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/motionlab FILES_MATCHING PATTERN "*.hpp")
  set(cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/motionlab)
  install(EXPORT motionlabTargets NAMESPACE motionlab:: DESTINATION ${cmake_dir})
  include(CMakePackageConfigHelpers)
  configure_package_config_file(cmake/motionlabConfig.cmake.in ${CMAKE_BINARY_DIR}/motionlabConfig.cmake
                                INSTALL_DESTINATION ${cmake_dir})
  write_basic_package_version_file(${CMAKE_BINARY_DIR}/motionlabConfigVersion.cmake COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_BINARY_DIR}/motionlabConfig.cmake ${CMAKE_BINARY_DIR}/motionlabConfigVersion.cmake DESTINATION ${cmake_dir})

  # `cpack -G DEB` in the build folder: motionlab_<version>_amd64.deb, its dependencies from dpkg-shlibdeps
  # (the LibTorch, yaml-cpp, fmt, ... the binaries link) and, recommended, the -dev packages a consumer of
  # the CMake package compiles against.
  set(CPACK_GENERATOR DEB)
  set(CPACK_PACKAGE_NAME motionlab)
  set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
  set(CPACK_PACKAGE_CONTACT "motionlab developers <motionlab@localhost>")
  set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Weakly and self-supervised class-agnostic motion prediction from LiDAR: losses, training, sweeps, reports")
  set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
  set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
  set(CPACK_DEBIAN_PACKAGE_SECTION science)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
  set(CPACK_DEBIAN_PACKAGE_DEPENDS "python3-torch")
  set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "libtorch-dev, libyaml-cpp-dev, libfmt-dev, libspdlog-dev, nlohmann-json3-dev, libsimdjson-dev, libeigen3-dev, libsqlite3-dev, libnanoflann-dev, zlib1g-dev, gnuplot-nox")
  set(CPACK_DEBIAN_PACKAGE_SUGGESTS "slurm-wlm")
  include(CPack)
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
