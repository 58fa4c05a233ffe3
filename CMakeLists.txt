cmake_minimum_required(VERSION 3.25)
project(cpdip VERSION 0.1.0 LANGUAGES CXX C
        DESCRIPTION "Cart-pole double inverted pendulum: power-based modelling, circuits, LQR, simulation")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CPDIP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CPDIP_BUILD_BENCH "Build the Google Benchmark program cpdip_bench" ON)
option(CPDIP_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CPDIP_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
# precompiled headers for the heaviest third-party headers (Eigen, fmt, CLI11,
# nlohmann-json, GoogleTest): in the library's many small files these headers
# are most of each one's time (unity targets skip them, CPDIP_UNITY)
option(CPDIP_PCH "Precompile the heavy third-party headers" ON)
# unity builds of the program and the test suite: their translation units are
# small and each parses CLI11, nlohmann-json, Eigen and fmt again, which is
# most of their compile time from nothing (the test command's two builds);
# off by default, where rebuilding one edited file matters more
option(CPDIP_UNITY "Unity builds of the program and the tests" OFF)

include(GNUInstallDirs)

# warnings are errors everywhere in this project (the brief's non-negotiable)
add_library(cpdip_warnings INTERFACE)
target_compile_options(cpdip_warnings INTERFACE -Wall -Wextra -Wpedantic -Werror)

option(CPDIP_PACKAGE_TEST "Test find_package(cpdip) from an outside project (needs an install)" ON)

if(CPDIP_FUZZ)
  # the library is instrumented for coverage; the fuzz target links libFuzzer itself
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(CPDIP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
# clang's sanitizer build also builds the libFuzzer targets, with coverage in
# the parsers' own sources (src/CMakeLists.txt): one build serves the test
# command's sanitizer and fuzz stages. CPDIP_FUZZ alone builds only the fuzz
# targets, over a library instrumented throughout.
set(CPDIP_FUZZ_BESIDE OFF)
if(CPDIP_SANITIZE AND NOT CPDIP_FUZZ AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  set(CPDIP_FUZZ_BESIDE ON)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(tomlplusplus REQUIRED)
# the reference BLAS and LAPACK through Debian's alternatives (libblas.so,
# liblapack.so): FindBLAS would otherwise link ATLAS's own libraries by name
# where libceres-dev has brought them in (scripts/deps.sh keeps the
# alternatives where they were: the same numbers on every machine)
set(BLA_VENDOR Generic)
find_package(LAPACK REQUIRED)
find_package(Threads REQUIRED)
# CRC-32 (the network protocol) and CRC-32C (the runtime's log) from Boost.CRC,
# header-only: Debian's libboost-dev
find_package(Boost 1.74 REQUIRED)
# Nelder-Mead for the swing fit (eq 24): Debian's libnlopt-cxx-dev gives
# nlopt.hpp (a header over the C API) and two configs, NLopt::nlopt (C, which
# has Nelder-Mead) and NLopt::nlopt_cxx; either serves.
find_package(NLopt REQUIRED)
if(TARGET NLopt::nlopt)
  set(CPDIP_NLOPT_TARGET NLopt::nlopt)
else()
  set(CPDIP_NLOPT_TARGET NLopt::nlopt_cxx)
endif()

# Ceres (Debian's libceres-dev): identify's least squares over a logged run,
# with automatic derivatives (ident/log_fit.cpp). Its target links ATLAS's
# libf77blas and libatlas by name, and the loader would then bind the
# reference LAPACK's calls to ATLAS's BLAS (other rounding in every LAPACK
# result, the program's and the Python module's apart): its BLAS and LAPACK
# are replaced by ours (the static libceres.a calls only standard LAPACK)
find_package(Ceres REQUIRED)
include(cmake/ceres_blas.cmake)

# SIMD: SLEEF (Debian's libsleef-dev) for sin/cos in vector registers, 1 ULP,
# and xsimd (libxsimd-dev, header-only) for the batch kernels' arithmetic
find_path(CPDIP_SLEEF_INCLUDE_DIR sleef.h REQUIRED)
find_library(CPDIP_SLEEF_LIBRARY NAMES sleef REQUIRED)
find_package(xsimd REQUIRED)

# IPOPT (Debian's coinor-libipopt-dev, with MUMPS) solves the swing-up plan's
# collocation (swingup/ipopt_adapter.cpp); its headers in include/coin
find_path(CPDIP_IPOPT_INCLUDE_DIR IpTNLP.hpp PATH_SUFFIXES coin coin-or REQUIRED)
find_library(CPDIP_IPOPT_LIBRARY NAMES ipopt REQUIRED)

# matio (Debian's libmatio-dev): MATLAB's .mat files beside the CSV and JSON
# (io/mat_file.cpp: trajectory.mat, log export --mat, lqr --mat)
find_path(CPDIP_MATIO_INCLUDE_DIR matio.h REQUIRED)
find_library(CPDIP_MATIO_LIBRARY NAMES matio REQUIRED)

# nlohmann-json: the program's JSON, and the live server's client messages
# (header-only: the installed libraries need nothing of it)
find_package(nlohmann_json 3 REQUIRED)
# The program before the library: Ninja (1.11) starts ready jobs in the order
# of build.ninja, and the program's few long unity batches then run beside
# the library's many short files rather than after them, the last of them
# alone on one core (the README's first command: half a minute)
if(NOT CPDIP_FUZZ)
  find_package(CLI11 REQUIRED)
  # MPI for roa, montecarlo and tune across machines: Debian's Open MPI when
  # the set-up has installed it (libopenmpi-dev); optional
  option(CPDIP_MPI "Split roa, montecarlo and tune over MPI ranks when MPI is found" ON)
  if(CPDIP_MPI)
    # FindMPI caches what it did not find; a build directory configured
    # before Open MPI was installed (the README's first command installs
    # none, the test command does) searches again, so the program gains MPI
    if(DEFINED CACHE{CPDIP_MPI_FOUND} AND NOT CPDIP_MPI_FOUND)
      get_cmake_property(cpdip_cache_vars CACHE_VARIABLES)
      foreach(v IN LISTS cpdip_cache_vars)
        if(v MATCHES "^MPI")
          unset(${v} CACHE)
        endif()
      endforeach()
    endif()
    set(MPI_CXX_SKIP_MPICXX ON)  # the C API only (the C++ bindings are deprecated)
    find_package(MPI COMPONENTS CXX)
    set(CPDIP_MPI_FOUND ${MPI_CXX_FOUND} CACHE INTERNAL "MPI found at the last configure")
  endif()
  if(MPI_CXX_FOUND)
    message(STATUS "cpdip: MPI ${MPI_CXX_VERSION} found: roa, montecarlo, tune run under mpirun")
  else()
    message(STATUS "cpdip: no MPI: roa, montecarlo and tune run on one machine")
  endif()
  add_subdirectory(apps/cpdip)
endif()

add_subdirectory(src)


if(NOT CPDIP_FUZZ)
  if(CPDIP_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
  endif()
  if(CPDIP_BUILD_BENCH)
    find_package(benchmark REQUIRED)
    add_subdirectory(bench)
  endif()
  if(CPDIP_FUZZ_BESIDE)
    add_subdirectory(fuzz)
  endif()
else()
  add_subdirectory(fuzz)
endif()

# The Python module (python/, docs/python.md): pybind11 (Debian's
# pybind11-dev) over the library, for Debian's Python 3 and its numpy. AUTO
# builds it when pybind11 and that Python are found; ON requires them.
set(CPDIP_PYTHON AUTO CACHE STRING "Build the Python module cpdip (AUTO, ON, OFF)")
set_property(CACHE CPDIP_PYTHON PROPERTY STRINGS AUTO ON OFF)
# (a sanitizer build's module would need the sanitizers' runtime preloaded
# into Python: AUTO leaves it out there)
if(CPDIP_SANITIZE AND CPDIP_PYTHON STREQUAL "AUTO")
  message(STATUS "cpdip: no Python module in a sanitizer build (CPDIP_PYTHON=ON to force it)")
elseif(NOT CPDIP_FUZZ AND NOT CPDIP_PYTHON STREQUAL "OFF")
  # Debian's interpreter, whose numpy, SciPy and pytest the tests use, unless
  # one is named (pip install . names its own, setup.py)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  set(PYBIND11_FINDPYTHON ON)
  if(CPDIP_PYTHON STREQUAL "ON")
    find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
    find_package(pybind11 2.6 CONFIG REQUIRED)
  else()
    find_package(Python 3.9 COMPONENTS Interpreter Development.Module)
    if(Python_FOUND)
      find_package(pybind11 2.6 CONFIG QUIET)
    endif()
  endif()
  if(pybind11_FOUND AND Python_FOUND)
    message(STATUS "cpdip: the Python module for ${Python_EXECUTABLE} (pybind11 ${pybind11_VERSION})")
    add_subdirectory(python)
  else()
    message(STATUS "cpdip: no Python module (needs pybind11-dev and python3-dev)")
  endif()
endif()

# installation and the find_package(cpdip) config
include(CMakePackageConfigHelpers)
install(DIRECTORY include/cpdip DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} PATTERN docs EXCLUDE)
# the firmware's protocol headers: runtime/protocol.hpp is built on them
install(DIRECTORY firmware/include/cpdip_fw DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(cpdip_installed cpdip)
if(TARGET cpdip_live)
  list(APPEND cpdip_installed cpdip_live)
endif()
install(TARGETS ${cpdip_installed} EXPORT cpdipTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT cpdipTargets NAMESPACE cpdip:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cpdip)
configure_package_config_file(cmake/cpdipConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/cpdipConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cpdip)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/cpdipConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/cpdipConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/cpdipConfigVersion.cmake
              cmake/ceres_blas.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cpdip)
