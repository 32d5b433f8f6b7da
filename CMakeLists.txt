cmake_minimum_required(VERSION 3.10)
project(sbd_cloth)
# The shell scripts of scripts/ (build, run, test, soak, ...) drive this source tree's own workspace (.ws/) and are
# not meant for an install space; the Python nodes are installed below (catkin_install_python).
#catkin_lint: ignore uninstalled_script

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(SBD_CLOTH_WARNINGS -Wall -Wextra -Wpedantic)
# The solver's kernels in SIMD lanes (GCC/Clang vector types, compiled for AVX2 + FMA and for any x86-64 and
# chosen at load time); OFF builds the same kernels on plain arrays, for compilers and targets without them
# (scripts/native_checks.sh builds and tests the core both ways).
option(SBD_CLOTH_SIMD "Solver kernels with GCC/Clang vector types and x86-64 target clones" ON)
if(SBD_CLOTH_SIMD)
  set(SBD_CLOTH_SIMD_DEFINITION SBD_CLOTH_SIMD=1)
else()
  set(SBD_CLOTH_SIMD_DEFINITION SBD_CLOTH_SIMD=0)
endif()

find_package(catkin REQUIRED COMPONENTS
  roscpp roslib std_msgs std_srvs geometry_msgs visualization_msgs tf2 tf2_ros tf2_eigen diagnostic_updater
  message_generation dynamic_reconfigure)
find_package(Eigen3 REQUIRED)
find_package(tinyobjloader CONFIG REQUIRED)
# Mesh obstacles and URDF mesh collision elements (STL, COLLADA, OBJ): Debian libassimp-dev.
find_package(assimp REQUIRED)
# The robot's collision geometry from its URDF (ROS adapter): Debian liburdf-dev.
find_package(urdf REQUIRED)
# External headers for every target here; users of the exported libraries get them through catkin_package().
include_directories(SYSTEM ${EIGEN3_INCLUDE_DIRS} ${catkin_INCLUDE_DIRS} ${urdf_INCLUDE_DIRS})
# oneTBB (Debian libtbb-dev): the solver's threads (SolverOptions::threads), a task_arena per solver. Found through
# oneTBB's own TBBConfig.cmake, not ROS's cmake_modules (whose old FindTBB catkin_lint expects here).
#catkin_lint: ignore_once missing_cmake_modules
find_package(TBB CONFIG REQUIRED)
# Bullet only for sbd_cloth_bench's side-by-side run (single precision, as Debian's default config gives it).
# Optional: without libbullet-dev the bench still builds and says that its peer is unavailable.
find_package(Bullet CONFIG QUIET)

# --- messages, services and live tuning (ROS adapter only) --------------------------------------------------------
add_message_files(FILES ClothCommand.msg ClothState.msg)
add_service_files(FILES Command.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)
# cfg/Cloth.cfg -> ClothConfig.h (dynamic_reconfigure: compliances, damping, substeps, gravity).
generate_dynamic_reconfigure_options(cfg/Cloth.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES sbd_cloth_core sbd_cloth_ros
  CATKIN_DEPENDS roscpp roslib std_msgs std_srvs geometry_msgs visualization_msgs tf2 tf2_ros message_runtime
    dynamic_reconfigure diagnostic_updater
  DEPENDS EIGEN3)

# --- ROS-free core: Eigen, tinyobjloader, assimp, oneTBB and the standard library only ----------------------------
add_library(sbd_cloth_core
  src/core/mesh.cpp
  src/core/obj_loader.cpp
  src/core/topology.cpp
  src/core/metrics.cpp
  src/core/obstacles.cpp
  src/core/obstacle_mesh.cpp
  src/core/obstacle_mesh_file.cpp
  src/core/solver_options.cpp
  src/core/bending.cpp
  src/core/parallel.cpp
  src/core/stages.cpp
  src/core/bending_rigidity.cpp
  src/core/fold_stops.cpp
  src/core/elastica.cpp
  src/core/material_presets.cpp
  src/core/cloth_solver.cpp
  src/core/self_collision.cpp
)
target_include_directories(sbd_cloth_core PUBLIC include)
target_link_libraries(sbd_cloth_core PRIVATE tinyobjloader::tinyobjloader assimp::assimp TBB::tbb)
# -fno-math-errno: sqrt in the kernels' lanes compiles to one vector instruction instead of a call per lane that
# may set errno (nothing here reads errno; the results are the same, sqrt is correctly rounded either way).
# -ffp-contract=off: no multiply-add is fused unless the source says so. GCC fuses a * b + c into one FMA
# wherever the target has it, i.e. in the kernels' x86-64-v3 and v4 clones but not in the plain x86-64 one,
# so the same cloth moved differently on CPUs with and without AVX2 (and on aarch64, which always has FMA);
# which product of a sum it fuses also changed with the shape of the code. Off, every machine computes each
# kernel lane as the reference kernels do (the 100 x 100 step is about 3 % slower, docs/results.md "Speed").
target_compile_options(sbd_cloth_core PRIVATE ${SBD_CLOTH_WARNINGS} -fno-math-errno -ffp-contract=off)
target_compile_definitions(sbd_cloth_core PRIVATE ${SBD_CLOTH_SIMD_DEFINITION})

# Benchmark of the core solver against Bullet's btSoftBody (timings live here, never in tests).
add_executable(sbd_cloth_bench bench/sbd_cloth_bench.cpp)
target_link_libraries(sbd_cloth_bench sbd_cloth_core)
target_compile_options(sbd_cloth_bench PRIVATE ${SBD_CLOTH_WARNINGS})
if(BULLET_FOUND)
  target_sources(sbd_cloth_bench PRIVATE bench/bullet_cloth.cpp)
  # catkin_lint cannot evaluate BulletConfig.cmake's variables (it sees "/"): the path is /usr/include/bullet.
  #catkin_lint: ignore_once external_directory
  target_include_directories(sbd_cloth_bench SYSTEM PRIVATE ${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR})
  target_compile_definitions(sbd_cloth_bench PRIVATE SBD_CLOTH_HAVE_BULLET ${BULLET_DEFINITIONS})
  # Only the soft-body stack: BULLET_LIBRARIES also names BulletInverseDynamics, which libbullet-dev does not ship.
  target_link_libraries(sbd_cloth_bench BulletSoftBody BulletDynamics BulletCollision LinearMath)
else()
  message(STATUS "sbd_cloth: Bullet not found, sbd_cloth_bench is built without its --peer bullet")
endif()

# The paper's figures as numbers (docs/results.md): ROS-free, like the bench.
add_executable(sbd_cloth_experiment bench/sbd_cloth_experiment.cpp bench/fabric_experiments.cpp)
target_link_libraries(sbd_cloth_experiment sbd_cloth_core)
target_compile_options(sbd_cloth_experiment PRIVATE ${SBD_CLOTH_WARNINGS})
# Its non-grid meshes live in the package's share directory, next to the executable in the devel and install
# spaces alike (the experiment looks them up relative to itself, so nothing points into the source tree).
set(SBD_CLOTH_EXPERIMENT_MESHES test/data/disc.obj test/data/hexagon_uv.obj)
file(COPY ${SBD_CLOTH_EXPERIMENT_MESHES} DESTINATION ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_SHARE_DESTINATION}/meshes)

# --- ROS adapter: parameters, message conversion, the node class ---------------------------------------------------
add_library(sbd_cloth_ros
  src/ros/parameters.cpp
  src/ros/mesh_params.cpp
  src/ros/solver_params.cpp
  src/ros/commands.cpp
  src/ros/marker_conversion.cpp
  src/ros/robot_colliders.cpp
  src/ros/cloth_node.cpp
  src/ros/cloth_diagnostics.cpp
)
target_include_directories(sbd_cloth_ros PUBLIC include)
target_link_libraries(sbd_cloth_ros PUBLIC sbd_cloth_core ${catkin_LIBRARIES} ${urdf_LIBRARIES})
target_compile_options(sbd_cloth_ros PRIVATE ${SBD_CLOTH_WARNINGS})
add_dependencies(sbd_cloth_ros ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg
  ${catkin_EXPORTED_TARGETS})

add_executable(sbd_cloth_node src/sbd_cloth_node.cpp)
target_link_libraries(sbd_cloth_node PRIVATE sbd_cloth_ros)
target_compile_options(sbd_cloth_node PRIVATE ${SBD_CLOTH_WARNINGS})

install(TARGETS sbd_cloth_ros sbd_cloth_node
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# --- install -------------------------------------------------------------------------------------------------------
install(TARGETS sbd_cloth_core sbd_cloth_bench sbd_cloth_experiment
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/sbd_cloth/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY launch config urdf DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# The robot demo's scripted /joint_states (launch/demo_robot.launch).
catkin_install_python(PROGRAMS nodes/demo_gripper_joints.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES ${SBD_CLOTH_EXPERIMENT_MESHES} DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/meshes)
# The demo's scripted gripper (launch/demo_grasp.launch) and the pictures of docs/results.md. The shell scripts of
# scripts/ (build, run, test, ...) drive the source tree's workspace and are not installed.
catkin_install_python(PROGRAMS scripts/demo_gripper.py scripts/plot_results.py
                      DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# --- tests ---------------------------------------------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  # Core unit tests: no ROS master, no ROS libraries.
  catkin_add_gtest(test_mesh test/core/test_mesh.cpp WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/test/data)
  target_link_libraries(test_mesh sbd_cloth_core ${GTEST_MAIN_LIBRARIES})
  target_compile_definitions(test_mesh PRIVATE SBD_CLOTH_TEST_DATA="${PROJECT_SOURCE_DIR}/test/data")
  catkin_add_gtest(test_topology test/core/test_topology.cpp)
  target_link_libraries(test_topology sbd_cloth_core ${GTEST_MAIN_LIBRARIES})
  foreach(core_test test_strain_triangle test_obstacles test_moving_obstacles test_metrics test_solver test_bending
                    test_extremes test_self_collision test_bending_rigidity
                    test_fold_stops)
    catkin_add_gtest(${core_test} test/core/${core_test}.cpp)
    target_link_libraries(${core_test} sbd_cloth_core ${GTEST_MAIN_LIBRARIES})
    target_compile_options(${core_test} PRIVATE ${SBD_CLOTH_WARNINGS})
    target_compile_definitions(${core_test} PRIVATE SBD_CLOTH_TEST_DATA="${PROJECT_SOURCE_DIR}/test/data")
  endforeach()
  # test_self_collision checks the grid of the rest filter (src/core/box_pairs.h) directly.
  target_include_directories(test_self_collision PRIVATE src/core)
  # test_solver checks the solver's threads (src/core/parallel.h) directly, with TBB limited by its global_control.
  target_include_directories(test_solver PRIVATE src/core)
  target_link_libraries(test_solver TBB::tbb)
  # The batched strain and spring kernels' tests read the private headers src/core/*_batch.h.
  foreach(kernel_test test_strain_triangle test_bending)
    target_include_directories(${kernel_test} PRIVATE src/core)
    target_compile_definitions(${kernel_test} PRIVATE ${SBD_CLOTH_SIMD_DEFINITION})
    # As the core (the spring batch is compared with the reference kernel to the bit).
    target_compile_options(${kernel_test} PRIVATE -fno-math-errno -ffp-contract=off)
  endforeach()

  # The benchmark runs and reports both engines in its JSON format (a smoke test: timings are not checked).
  add_test(NAME sbd_cloth_bench_smoke
           COMMAND sbd_cloth_bench --n 8 --seconds 0.1 --peer bullet --json)
  set_tests_properties(sbd_cloth_bench_smoke PROPERTIES PASS_REGULAR_EXPRESSION
    "\"engine\": \"sbd_cloth\", \"n\": 8, \"vertices\": 64, \"triangles\": 98, \"constraints\": 294.*\"engine\": \"bullet\", \"n\": 8, \"vertices\": 64, \"triangles\": 98.*\"engine\": \"ratio\", \"n\": 8")
  # Every experiment runs on tiny meshes and prints well-formed JSON lines with the documented fields.
  add_test(NAME sbd_cloth_experiment_smoke
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/check_experiment_output.py
                   $<TARGET_FILE:sbd_cloth_experiment>)

  # The repository itself: every relative link and picture of README.md and docs/*.md is a tracked file and nothing
  # points outside the repository; every third-party Python module imported anywhere comes from a Debian package
  # that scripts/install_deps.sh names (so a fresh machine gets it from the test command).
  add_test(NAME doc_links COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/check_doc_links.py ${PROJECT_SOURCE_DIR})
  add_test(NAME python_deps
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/check_python_deps.py ${PROJECT_SOURCE_DIR})

  # rostests: each .test starts its own master; the marker scenarios share launch/cloth.launch and the
  # test_markers fixture, which reads its expectations from private parameters set in the .test file.
  find_package(rostest REQUIRED)
  add_rostest_gtest(test_markers test/ros/markers.test test/ros/test_markers.cpp)
  target_include_directories(test_markers PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(test_markers ${catkin_LIBRARIES})
  add_dependencies(test_markers sbd_cloth_node ${PROJECT_NAME}_generate_messages_cpp ${catkin_EXPORTED_TARGETS})
  add_rostest(test/ros/markers_inline.test DEPENDENCIES test_markers sbd_cloth_node)
  add_rostest(test/ros/markers_no_wireframe.test DEPENDENCIES test_markers sbd_cloth_node)
  add_rostest(test/ros/markers_obj.test DEPENDENCIES test_markers sbd_cloth_node)
  add_rostest(test/ros/markers_default_config.test DEPENDENCIES test_markers sbd_cloth_node)
  add_rostest(test/ros/markers_demo_config.test DEPENDENCIES test_markers sbd_cloth_node)
  # Every parameter error message, against a real parameter server (no node started).
  add_rostest_gtest(test_mesh_params test/ros/mesh_params.test test/ros/test_mesh_params.cpp)
  target_link_libraries(test_mesh_params sbd_cloth_ros)
  # The running node: rates and counts, commands and their error texts, reset, grasps following a tf frame.
  add_rostest_gtest(test_node test/ros/node_commands.test test/ros/test_node.cpp)
  target_include_directories(test_node PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(test_node ${catkin_LIBRARIES})
  add_dependencies(test_node sbd_cloth_node ${PROJECT_NAME}_generate_messages_cpp ${catkin_EXPORTED_TARGETS})
  add_rostest(test/ros/node_rates.test DEPENDENCIES test_node sbd_cloth_node)
  add_rostest(test/ros/node_grasp.test DEPENDENCIES test_node sbd_cloth_node)
  add_rostest(test/ros/node_sim_time.test DEPENDENCIES test_node sbd_cloth_node)
  # Python rostests that import this package's messages: ctest runs them in catkin's cached environment, whose
  # PYTHONPATH lacks the devel space when it did not exist yet at the first configure (a fresh clone), so the
  # .test files put it on the test node's PYTHONPATH (arg python_path).
  set(_python_path "python_path:=${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_PYTHON_DESTINATION}")
  # Extreme inputs to the running node (issue 7): a grasp frame teleported 10 m, two corners pulled 10 m apart,
  # gravity 1000 m/s^2 (test/ros/test_extreme.py).
  add_rostest(test/ros/node_extreme_grasp.test ARGS ${_python_path}
              DEPENDENCIES sbd_cloth_node ${PROJECT_NAME}_generate_messages_py)
  add_rostest(test/ros/node_extreme_gravity.test ARGS ${_python_path}
              DEPENDENCIES sbd_cloth_node ${PROJECT_NAME}_generate_messages_py)
  # Moving obstacles and the robot's colliders (issue 14, test/ros/test_robot_contact.py): a box on a tf frame pushes
  # a lying cloth, a table on a tf frame carries it and holds its pose when the frame is lost, two URDF fingers
  # (robot_state_publisher) pinch a hanging cloth and lift it by friction, and let it slip with friction 0.
  foreach(contact_test obstacle_push obstacle_carry robot_pinch robot_pinch_slip)
    add_rostest(test/ros/${contact_test}.test ARGS ${_python_path}
                DEPENDENCIES sbd_cloth_node ${PROJECT_NAME}_generate_messages_py)
  endforeach()
  # Self-collision (issue 13): fold in half with and without it, crumple (test/ros/test_self_collision.py).
  foreach(scenario fold disabled crumple)
    add_rostest(test/ros/self_collision_${scenario}.test ARGS ${_python_path}
                DEPENDENCIES sbd_cloth_node ${PROJECT_NAME}_generate_messages_py)
  endforeach()
  # 60 s soak run on a 64 x 64 cloth (test/ros/soak.py; scripts/soak.sh SECONDS for longer runs).
  add_rostest(test/ros/soak.test ARGS ${_python_path} DEPENDENCIES sbd_cloth_node ${PROJECT_NAME}_generate_messages_py)
  # One source of truth for the defaults: the keys the loaders declare against docs/node.md, config/default.yaml and
  # cfg/Cloth.cfg; /diagnostics (OK, a lost grasp frame, an over-stretched cloth); the grasp demo, headless.
  add_rostest_gtest(test_parameter_defaults test/ros/parameter_defaults.test test/ros/test_parameter_defaults.cpp)
  target_link_libraries(test_parameter_defaults sbd_cloth_ros)
  target_compile_definitions(test_parameter_defaults PRIVATE SBD_CLOTH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_rostest(test/ros/node_diagnostics.test ARGS ${_python_path}
              DEPENDENCIES sbd_cloth_node ${PROJECT_NAME}_generate_messages_py)
  add_rostest(test/ros/demo_grasp.test ARGS ${_python_path}
              DEPENDENCIES sbd_cloth_node ${PROJECT_NAME}_generate_messages_py)
  # Command checks, selection and application without ROS communication (no master).
  catkin_add_gtest(test_commands test/ros/test_commands.cpp)
  target_link_libraries(test_commands sbd_cloth_ros ${GTEST_MAIN_LIBRARIES})
  target_compile_options(test_commands PRIVATE ${SBD_CLOTH_WARNINGS})
  # Broken configs: the node binary must exit non-zero with the error text and publish nothing.
  add_rostest(test/ros/broken_mesh.test DEPENDENCIES sbd_cloth_node)
endif()
