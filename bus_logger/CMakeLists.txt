# bus_logger: lockstep LCM event logger (lcm-logger format).
add_executable(bus_logger bus_logger.cpp)
lcm_target_link_libraries(bus_logger auvsim_node_logic auv_lcmtypes lcm)
target_compile_options(bus_logger PRIVATE -Wall -Wextra)
