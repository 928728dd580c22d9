# plant_mujoco: the MuJoCo 2.2 hull process.
#   core/   pure hydrodynamics, thrusters, sensors, the water current (Eigen only)       -> auvsim_core
#   hull/   vehicle config, MJCF generation, MuJoCo stepping with added mass (no LCM) -> auvsim_hull
#   node/   its pure parts (no LCM, no MuJoCo): command validation and watchdog, real-time
#           pacing and clock statistics, run ids                      -> auvsim_node_logic
#           and the LCM wiring, lockstep / real-time clock              -> plant_mujoco (with main.cpp)
# The unit tests (GoogleTest) only with AUVSIM_BUILD_TESTS (the top-level CMakeLists.txt).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(mujoco 2.2.2 EXACT REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

add_library(auvsim_core STATIC
  src/core/added_mass.cpp
  src/core/hydrodynamics.cpp
  src/core/thruster.cpp
  src/core/sensor.cpp
  src/core/current.cpp)
target_include_directories(auvsim_core PUBLIC src)
target_link_libraries(auvsim_core PUBLIC Eigen3::Eigen)
target_compile_options(auvsim_core PRIVATE -Wall -Wextra)

add_library(auvsim_hull STATIC
  src/hull/vehicle_config.cpp
  src/hull/mjcf.cpp
  src/hull/hull_sim.cpp)
target_include_directories(auvsim_hull PUBLIC src)
# auv_lcmtypes: the generated headers, for the contract's constants only (nav_t::VALID_*); nothing is sent here
target_link_libraries(auvsim_hull PUBLIC auvsim_core auv_lcmtypes mujoco::mujoco nlohmann_json::nlohmann_json)
target_compile_options(auvsim_hull PRIVATE -Wall -Wextra)

# The node's pure parts (no LCM, no MuJoCo): thruster command validation and the watchdog, the
# real-time pacing and its clock statistics, the run id rules; for the node, the bus logger and
# their unit tests.
add_library(auvsim_node_logic STATIC
  src/node/command_gate.cpp
  src/node/tick_pacer.cpp
  src/node/timing_stats.cpp
  src/node/run_id.cpp)
target_include_directories(auvsim_node_logic PUBLIC src)
target_compile_options(auvsim_node_logic PRIVATE -Wall -Wextra)

add_executable(plant_mujoco
  src/node/plant_node.cpp
  src/node/side_thread.cpp
  src/node/keep_awake.cpp
  src/main.cpp)
lcm_target_link_libraries(plant_mujoco auvsim_hull auvsim_node_logic auv_lcmtypes lcm)
target_compile_options(plant_mujoco PRIVATE -Wall -Wextra)

if(AUVSIM_BUILD_TESTS)
  include(GoogleTest)
  # The physics: core and hull (MuJoCo).
  add_executable(plant_core_tests
    tests/added_mass_test.cpp
    tests/hydrodynamics_test.cpp
    tests/thruster_test.cpp
    tests/sensor_test.cpp
    tests/current_test.cpp
    tests/current_hull_test.cpp
    tests/hull_sim_test.cpp
    tests/mujoco_ownership_test.cpp)
  target_link_libraries(plant_core_tests PRIVATE auvsim_hull GTest::gtest_main)
  target_compile_options(plant_core_tests PRIVATE -Wall -Wextra)
  gtest_discover_tests(plant_core_tests DISCOVERY_TIMEOUT 30)
  # The node's pure parts, linked without MuJoCo and LCM: the build shows they need neither.
  add_executable(plant_node_logic_tests
    tests/command_gate_test.cpp
    tests/tick_pacer_test.cpp
    tests/timing_stats_test.cpp
    tests/run_id_test.cpp)
  target_link_libraries(plant_node_logic_tests PRIVATE auvsim_node_logic GTest::gtest_main)
  target_compile_options(plant_node_logic_tests PRIVATE -Wall -Wextra)
  gtest_discover_tests(plant_node_logic_tests DISCOVERY_TIMEOUT 30)
endif()
