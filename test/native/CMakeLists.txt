# Native checks outside catkin (scripts/native_checks.sh runs them as part of scripts/test.sh):
#  - the ROS-free core and its gtests built with AddressSanitizer and UndefinedBehaviorSanitizer, failing on the
#    first report (-fno-sanitize-recover=all);
#  - the core built with SBD_CLOTH_SIMD=0 (the portable kernels, no vector types or target clones) and the
#    solver, kernel and self-collision gtests against it;
#  - libFuzzer targets (clang only) for the OBJ loader, the inline mesh parameters and the command checks, each
#    replaying its committed corpus and then fuzzing for SBD_CLOTH_FUZZ_SECONDS.
cmake_minimum_required(VERSION 3.10)
project(sbd_cloth_native_checks CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(SBD_CLOTH_FUZZ_SECONDS 10 CACHE STRING "Seconds each fuzz target runs in its test, after its corpus")
# The catkin build's generated message headers (ClothCommand.h), for the command target.
set(SBD_CLOTH_MESSAGE_INCLUDE "" CACHE PATH "devel/include of the catkin workspace")

get_filename_component(REPO "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
find_package(Eigen3 REQUIRED)
find_package(tinyobjloader CONFIG REQUIRED)
find_package(assimp REQUIRED)
find_package(GTest REQUIRED)
find_package(TBB CONFIG REQUIRED)
enable_testing()

set(CORE_SOURCES
  ${REPO}/src/core/mesh.cpp
  ${REPO}/src/core/obj_loader.cpp
  ${REPO}/src/core/topology.cpp
  ${REPO}/src/core/metrics.cpp
  ${REPO}/src/core/obstacles.cpp
  ${REPO}/src/core/obstacle_mesh.cpp
  ${REPO}/src/core/obstacle_mesh_file.cpp
  ${REPO}/src/core/solver_options.cpp
  ${REPO}/src/core/bending.cpp
  ${REPO}/src/core/parallel.cpp
  ${REPO}/src/core/stages.cpp
  ${REPO}/src/core/bending_rigidity.cpp
  ${REPO}/src/core/fold_stops.cpp
  ${REPO}/src/core/elastica.cpp
  ${REPO}/src/core/material_presets.cpp
  ${REPO}/src/core/cloth_solver.cpp
  ${REPO}/src/core/self_collision.cpp
)
set(SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
# As the package's core (CMakeLists.txt): no multiply-add fused unless the source says so, so that these builds
# compute the positions the GCC build does instead of whatever FMAs clang would form in the AVX2 clones.
set(CORE_FLOAT_FLAGS -ffp-contract=off)

# --- sanitized core and core gtests --------------------------------------------------------------------------
add_library(core_sanitized STATIC ${CORE_SOURCES})
target_include_directories(core_sanitized PUBLIC ${REPO}/include ${EIGEN3_INCLUDE_DIRS})
target_link_libraries(core_sanitized PRIVATE tinyobjloader::tinyobjloader assimp::assimp TBB::tbb)
target_include_directories(core_sanitized PRIVATE ${REPO}/src/core)
target_compile_options(core_sanitized PUBLIC ${SANITIZERS} ${CORE_FLOAT_FLAGS})
target_compile_definitions(core_sanitized PUBLIC SBD_CLOTH_SIMD=1)
target_link_options(core_sanitized PUBLIC ${SANITIZERS})

# The 50 x 50 corner drop (7 s in the catkin build, about 75 s under the sanitizers, half of its suite) runs in
# the catkin build only: its contacts take the code paths of the fold, crumple and teleport tests, which run here.
set(test_self_collision_sanitized_arguments --gtest_filter=-SelfCollisionSolver.ClothFallingFromACornerOverItself)
# Likewise the 100 x 100 corner fall of the fold stops (2.5 s in the catkin build, 90 s under the sanitizers): the
# 25 x 25 and 50 x 50 falls take the same code paths.
set(test_fold_stops_sanitized_arguments --gtest_filter=-FoldStops.AHundredByHundredClothFallingFromACornerCollapsesNoTriangleAndOverstretchesNoEdge)
# And test_solver's comparison of 1, 2 and 3 threads (6 s in the catkin build, 119 s under the sanitizers, the
# longest of these suites, which put the test command 1.5 s over its 20 minutes): every chunk body it runs on TBB's
# workers runs inline, with the same bounds, in the one-thread tests here; what it checks, bit-identical results,
# the catkin build checks.
set(test_solver_sanitized_arguments --gtest_filter=-ClothSolver.EveryThreadCountGivesBitIdenticalStates)
foreach(core_test test_mesh test_topology test_strain_triangle test_obstacles test_moving_obstacles test_metrics test_solver
                  test_bending test_extremes test_self_collision test_bending_rigidity
                  test_fold_stops)
  add_executable(${core_test}_sanitized ${REPO}/test/core/${core_test}.cpp)
  target_link_libraries(${core_test}_sanitized core_sanitized GTest::gtest_main TBB::tbb)
  target_compile_definitions(${core_test}_sanitized PRIVATE SBD_CLOTH_TEST_DATA="${REPO}/test/data")
  target_include_directories(${core_test}_sanitized PRIVATE ${REPO}/src/core)
  add_test(NAME ${core_test}_sanitized COMMAND ${core_test}_sanitized ${${core_test}_sanitized_arguments})
  set_tests_properties(${core_test}_sanitized PROPERTIES
    WORKING_DIRECTORY ${REPO}/test/data
    # Any sanitizer report fails the test, even one gtest would not notice.
    FAIL_REGULAR_EXPRESSION "ERROR: AddressSanitizer|runtime error:|ERROR: LeakSanitizer"
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
endforeach()
# scripts/native_checks.sh runs these on both cores; ctest starts the costliest first (seconds under the
# sanitizers on this machine, 2026-12) so that the long ones do not end up queued behind each other.
set_tests_properties(test_self_collision_sanitized PROPERTIES COST 80)
set_tests_properties(test_solver_sanitized PROPERTIES COST 26)
set_tests_properties(test_extremes_sanitized PROPERTIES COST 106)
set_tests_properties(test_fold_stops_sanitized PROPERTIES COST 45)

# --- portable core (SBD_CLOTH_SIMD=0), optimised like a release build, no sanitizers --------------------------
add_library(core_scalar STATIC ${CORE_SOURCES})
target_include_directories(core_scalar PUBLIC ${REPO}/include ${EIGEN3_INCLUDE_DIRS})
target_link_libraries(core_scalar PRIVATE tinyobjloader::tinyobjloader assimp::assimp TBB::tbb)
target_compile_definitions(core_scalar PUBLIC SBD_CLOTH_SIMD=0)
target_compile_options(core_scalar PRIVATE -O2 -Wall -Wextra -Wpedantic)
target_compile_options(core_scalar PUBLIC ${CORE_FLOAT_FLAGS})
# test_self_collision: its motion boxes are four-wide vector bounds with a portable fallback too.
foreach(core_test test_strain_triangle test_bending test_solver test_self_collision)
  add_executable(${core_test}_scalar ${REPO}/test/core/${core_test}.cpp)
  target_include_directories(${core_test}_scalar PRIVATE ${REPO}/src/core)
  target_compile_options(${core_test}_scalar PRIVATE -O2)
  target_link_libraries(${core_test}_scalar core_scalar GTest::gtest_main TBB::tbb)
  target_compile_definitions(${core_test}_scalar PRIVATE SBD_CLOTH_TEST_DATA="${REPO}/test/data")
  add_test(NAME ${core_test}_scalar COMMAND ${core_test}_scalar)
  set_tests_properties(${core_test}_scalar PROPERTIES WORKING_DIRECTORY ${REPO}/test/data)
endforeach()

# --- fuzz targets (clang's libFuzzer) -------------------------------------------------------------------------
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  set(FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_library(core_fuzz STATIC ${CORE_SOURCES})
  target_include_directories(core_fuzz PUBLIC ${REPO}/include ${EIGEN3_INCLUDE_DIRS})
  target_link_libraries(core_fuzz PRIVATE tinyobjloader::tinyobjloader assimp::assimp TBB::tbb)
  target_compile_options(core_fuzz PUBLIC ${FUZZ_FLAGS} ${CORE_FLOAT_FLAGS})
  target_compile_definitions(core_fuzz PUBLIC SBD_CLOTH_SIMD=1)

  set(FUZZ_TARGETS fuzz_obj_loader fuzz_inline_mesh)
  if(SBD_CLOTH_MESSAGE_INCLUDE)
    list(APPEND FUZZ_TARGETS fuzz_commands)
  else()
    message(STATUS "sbd_cloth: no SBD_CLOTH_MESSAGE_INCLUDE, fuzz_commands is not built")
  endif()
  foreach(target ${FUZZ_TARGETS})
    add_executable(${target} ${REPO}/test/fuzz/${target}.cpp)
    target_link_libraries(${target} core_fuzz)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  endforeach()
  if(SBD_CLOTH_MESSAGE_INCLUDE)
    target_sources(fuzz_commands PRIVATE ${REPO}/src/ros/commands.cpp)
    # Only the generated message structs and their ROS headers (Debian's, under /usr/include); no ROS library.
    target_include_directories(fuzz_commands PRIVATE ${SBD_CLOTH_MESSAGE_INCLUDE})
    target_link_libraries(fuzz_commands rostime)
  endif()

  # Each target: its committed corpus (every past finding is kept there, so it is replayed on every run), then
  # new inputs for SBD_CLOTH_FUZZ_SECONDS into a scratch corpus in the build folder.
  foreach(target ${FUZZ_TARGETS})
    string(REPLACE "fuzz_" "" corpus ${target})
    set(scratch ${CMAKE_CURRENT_BINARY_DIR}/corpus_${corpus})
    file(MAKE_DIRECTORY ${scratch})
    add_test(NAME ${target}
             COMMAND ${target} -max_total_time=${SBD_CLOTH_FUZZ_SECONDS} -max_len=4096 -rss_limit_mb=2048
                     -timeout=10 -print_final_stats=1 ${scratch} ${REPO}/test/fuzz/corpus/${corpus})
    set_tests_properties(${target} PROPERTIES
      TIMEOUT 600
      ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
  endforeach()
endif()
