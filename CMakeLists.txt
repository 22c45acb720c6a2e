cmake_minimum_required(VERSION 3.20)
project(pfsph VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
option(PFSPH_NATIVE "Optimise for the building machine (-march=native)" ON)
# -fno-math-errno lets sqrt vectorise (changes no result); -ffp-contract=off keeps every
# pair term bit-antisymmetric whichever code path (SIMD or scalar) evaluates it.
add_compile_options(-Wall -Wextra -Wno-unused-parameter -fno-math-errno -ffp-contract=off)
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O3)
  if(PFSPH_NATIVE)
    add_compile_options(-march=native)
  endif()
endif()

find_package(OpenMP REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(CLI11 CONFIG REQUIRED)
# MPI (several processes, `mpirun -np N pfsph run ...`): used when found, which
# scripts/install-deps.sh makes sure of; without it pfsph runs as one process.
find_package(MPI COMPONENTS CXX)

configure_file(src/version.hpp.in ${CMAKE_BINARY_DIR}/generated/pfsph_version.hpp)

# One library per layer; each directory's .cpp files form it (see docs/architecture.md).
function(pfsph_layer name dir)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${dir}/*.cpp)
  add_library(${name} STATIC ${srcs})
  target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/generated)
  target_link_libraries(${name} PUBLIC ${ARGN})
endfunction()

file(GLOB physics_srcs CONFIGURE_DEPENDS src/core/*.cpp src/physics/*.cpp)
add_library(pfsph_core STATIC ${physics_srcs})
target_include_directories(pfsph_core PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(pfsph_core PUBLIC OpenMP::OpenMP_CXX fmt::fmt)
if(MPI_CXX_FOUND)
  target_link_libraries(pfsph_core PUBLIC MPI::MPI_CXX)
  target_compile_definitions(pfsph_core PUBLIC PFSPH_HAVE_MPI=1)
endif()

pfsph_layer(pfsph_io io pfsph_core PkgConfig::TOMLPP nlohmann_json::nlohmann_json)
pfsph_layer(pfsph_geometry geometry pfsph_io)
pfsph_layer(pfsph_analysis analysis pfsph_io)
pfsph_layer(pfsph_sim sim pfsph_geometry pfsph_analysis)

# The CLI: apps/pfsph.cpp (main and the option wiring), apps/cli_checks.cpp, and one file
# per analyze command in apps/analyze/ with the helpers they share.
file(GLOB app_srcs CONFIGURE_DEPENDS apps/*.cpp apps/analyze/*.cpp)
add_executable(pfsph ${app_srcs})
target_include_directories(pfsph PRIVATE ${CMAKE_SOURCE_DIR}/apps)
target_link_libraries(pfsph PRIVATE pfsph_sim CLI11::CLI11)
set_target_properties(pfsph PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# Tests: tests/<layer>_<topic>_test.cpp links pfsph_<layer> (and what it depends on).
enable_testing()
find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB test_srcs CONFIGURE_DEPENDS tests/*_test.cpp)
foreach(t ${test_srcs})
  get_filename_component(tname ${t} NAME_WE)
  string(REGEX MATCH "^[a-z]+" layer ${tname})
  add_executable(${tname} ${t})
  target_link_libraries(${tname} PRIVATE pfsph_${layer} GTest::gtest_main)
  target_compile_definitions(${tname} PRIVATE PFSPH_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                              PFSPH_BINARY_DIR="${CMAKE_BINARY_DIR}")
  gtest_discover_tests(${tname} DISCOVERY_TIMEOUT 60)
endforeach()
# Tests that also need a layer beside their own (generated surfaces measured by the analysis).
if(TARGET geometry_self_affine_test)
  target_link_libraries(geometry_self_affine_test PRIVATE pfsph_analysis)
endif()
if(TARGET geometry_height_field_test)
  target_link_libraries(geometry_height_field_test PRIVATE pfsph_analysis)
endif()
# Script-level tests (CLI end to end, restart equivalence, validation fast tier).
file(GLOB script_tests CONFIGURE_DEPENDS tests/*_test.sh)
foreach(t ${script_tests})
  get_filename_component(tname ${t} NAME_WE)
  # (the several-process test needs a build with MPI)
  if(tname STREQUAL "cli_mpi_test" AND NOT MPI_CXX_FOUND)
    continue()
  endif()
  add_test(NAME ${tname} COMMAND bash ${t} $<TARGET_FILE:pfsph> ${CMAKE_SOURCE_DIR})
endforeach()
