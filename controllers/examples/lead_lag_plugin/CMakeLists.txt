# An out-of-tree loopbench plugin, built against an installed bench:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<loopbench prefix> && cmake --build build
# gives build/liblead_lag.so, used from a scenario as
#   [controller]
#   type = "plugin"
#   [controller.params]
#   library = "build/liblead_lag.so"
#   name = "lead_lag"
cmake_minimum_required(VERSION 3.16)
project(lead_lag_plugin LANGUAGES C)

find_package(loopbench 0.2 REQUIRED)

add_library(lead_lag MODULE lead_lag.c)
target_link_libraries(lead_lag PRIVATE loopbench::plugin_abi m)
set_target_properties(lead_lag PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                                          C_VISIBILITY_PRESET hidden)
target_compile_options(lead_lag PRIVATE -Wall -Wextra -pedantic)
