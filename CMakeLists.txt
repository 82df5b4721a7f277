cmake_minimum_required(VERSION 3.25)
project(lpbf VERSION 0.1.0 LANGUAGES C CXX)

# Why these defaults: binaries must run on every machine of this kind (x86-64-v3),
# and NaN/Inf checks must survive optimisation (never -ffinite-math-only).
option(LPBF_NATIVE "Build for -march=native instead of x86-64-v3" OFF)
option(LPBF_SANITIZE "Build with -fsanitize=address,undefined" OFF)
# Tests, fuzz replays and benchmarks are on by default (scripts/test needs them and turns them on
# explicitly); scripts/demo turns them off and builds only `lpbf`.
option(LPBF_BUILD_TESTS "Build the GoogleTest suite and the script tests" ON)
option(LPBF_BUILD_FUZZ "Build the fuzz corpus replay tests (tests/fuzz; with LPBF_BUILD_TESTS)" ON)
option(LPBF_BUILD_BENCH "Build the Google Benchmark kernels" ON)
option(LPBF_FUZZ "Build libFuzzer targets (clang only; see scripts/fuzz)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(LPBF_NATIVE)
  set(LPBF_ARCH_FLAGS -march=native)
else()
  set(LPBF_ARCH_FLAGS -march=x86-64-v3)
endif()
# Release is -O3 -DNDEBUG (CMake's GCC default); scripts/test's sanitizer tree overrides it
# with -DCMAKE_CXX_FLAGS_RELEASE=-O1 (asserts on), which a set() here would silently undo.
add_compile_options(${LPBF_ARCH_FLAGS} -Wall -Wextra -fno-finite-math-only)
if(LPBF_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(LPBF_SANITIZE)
  # GCC 12 reports -Wmaybe-uninitialized false positives inside libstdc++ under ASan.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
                      -Wno-maybe-uninitialized)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 REQUIRED NO_MODULE)
# The C API only: linking libhdf5_cpp loads its static terminator, which calls H5close at exit
# even after H5dont_atexit() and crashed (ASan: SEGV in H5F__close_cb) after a failed write.
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(MPI REQUIRED COMPONENTS CXX)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(SQLite3 REQUIRED)
find_package(NLopt REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
if(LPBF_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(LPBF_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

add_subdirectory(solver)
add_subdirectory(campaign)

# `cmake --install BUILD --prefix P`: P/bin/lpbf and P/share/lpbf/{scripts,designs,data}. lpbf
# looks for its scripts at bin/../share/lpbf first, then in the source tree it was built from
# (campaign/app/resources.cpp).
include(GNUInstallDirs)
set(LPBF_SHARE_SUBDIR "${CMAKE_INSTALL_DATADIR}/lpbf")
file(RELATIVE_PATH _share_from_bin "/prefix/${CMAKE_INSTALL_BINDIR}" "/prefix/${LPBF_SHARE_SUBDIR}")
target_compile_definitions(lpbf PRIVATE LPBF_SOURCE_TREE="${CMAKE_SOURCE_DIR}" LPBF_SHARE_FROM_BIN="${_share_from_bin}")
install(TARGETS lpbf RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
file(GLOB _plot_scripts CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/scripts/*.py)
install(PROGRAMS ${_plot_scripts} DESTINATION ${LPBF_SHARE_SUBDIR}/scripts)
install(DIRECTORY designs data DESTINATION ${LPBF_SHARE_SUBDIR})
if(LPBF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LPBF_BUILD_BENCH)
  add_subdirectory(bench)
endif()
