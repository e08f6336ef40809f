cmake_minimum_required(VERSION 3.22)
project(vibrodem VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Release, Debug, RelWithDebInfo, Sanitize or Fuzz" FORCE)
endif()
# The instruction set the build targets: native for this machine. A cluster whose compute
# nodes differ from the build host takes a portable level, e.g. -DVIBRODEM_ARCH=x86-64-v3
# (AVX2) or x86-64-v4 (AVX-512), which xsimd then uses as its batch width (docs/sweeps.md, "Building for a cluster").
set(VIBRODEM_ARCH "native" CACHE STRING "the -march the build targets: native, x86-64-v3, x86-64-v4, ...")
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -march=${VIBRODEM_ARCH} -DNDEBUG")
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O3 -march=${VIBRODEM_ARCH} -g -DNDEBUG")
# tests under address and undefined-behaviour sanitizers: cmake -DCMAKE_BUILD_TYPE=Sanitize
set(CMAKE_CXX_FLAGS_SANITIZE "-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined")
set(CMAKE_EXE_LINKER_FLAGS_SANITIZE "-fsanitize=address,undefined")
# libFuzzer targets under the same sanitizers, with clang: cmake -DCMAKE_BUILD_TYPE=Fuzz
# -DCMAKE_CXX_COMPILER=clang++-14 (builds fuzz/ only)
set(CMAKE_CXX_FLAGS_FUZZ "-O1 -g -march=${VIBRODEM_ARCH} -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -Wno-pass-failed")
set(CMAKE_EXE_LINKER_FLAGS_FUZZ "-fsanitize=address,undefined")
add_compile_options(-Wall -Wextra -Wpedantic)
# nothing reads errno: without this GCC keeps every std::sqrt of a loop scalar (its errno
# path), and the per-grain loops lose their vectors (the near lists' budgets in kick_drift)
add_compile_options(-fno-math-errno)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(xsimd 8.1 REQUIRED)
# Debian's xsimd 8.1 config lists a link dependency on xtl, which Debian does not ship and
# xsimd (header-only) does not need: drop it, or every target fails to link with -lxtl.
set_target_properties(xsimd PROPERTIES INTERFACE_LINK_LIBRARIES "")
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus 3.3 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(fmt 9 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)

configure_file(tools/version.hpp.in ${CMAKE_BINARY_DIR}/generated/vibrodem_version.hpp @ONLY)

add_subdirectory(kernel)
add_subdirectory(geometry)
add_subdirectory(observables)
add_subdirectory(tools)

enable_testing()
if(CMAKE_BUILD_TYPE STREQUAL "Fuzz")
  add_subdirectory(fuzz)
else()
  add_subdirectory(tests)
  add_subdirectory(bench)
endif()

# cmake --install build --prefix PREFIX: PREFIX/bin/vibrodem, the plotting tools and scenes in
# PREFIX/share/vibrodem
install(TARGETS vibrodem RUNTIME DESTINATION bin)
install(PROGRAMS tools/plot.py tools/paper_figures.py DESTINATION share/vibrodem/tools)
install(DIRECTORY scenes sweeps DESTINATION share/vibrodem)
