# Controllers see only core (signals, parameters): never models or engines.
add_library(lb_controllers STATIC registry.cc loops.cc output_limits.cc incremental.cc pid/pid.cc
                                  pid_velocity/pid_velocity.cc tdc/tdc.cc open_loop/open_loop.cc
                                  nctf/nctf.cc relay/relay.cc
                                  skyhook/skyhook.cc task_pd/task_pd.cc
                                  virtual_wall/virtual_wall.cc mrpid/mrpid.cc
                                  mrpid/wavelet_bank.cc wavenet_pid/wavenet_pid.cc
                                  discrete_tf/discrete_tf.cc)
target_include_directories(lb_controllers PUBLIC ${LB_ROOT})
target_link_libraries(lb_controllers PUBLIC lb_core)
