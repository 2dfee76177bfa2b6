# renders: scene geometry against a pinhole model and an analytic silhouette, forward
# kinematics of every model with visuals, a reference image, video frame count and duration
# (ffprobe), missing/failing ffmpeg, trace and XY plots, options. Tests needing GL, ffmpeg,
# a font or PLplot's cairo drivers WARN and return when the machine lacks them. lb_models is
# linked here only (for the SCARA's spec); the library itself sees lb_spec alone. lb_run
# provides the recorder.
if(NOT TARGET lb_renders)
  message(STATUS "tests/renders skipped: lb_renders is not part of this build "
                 "(add_subdirectory(renders) before tests)")
  return()
endif()
lb_add_test(renders_test
  SOURCES options_test.cc scene_test.cc video_test.cc run_test.cc xy_plot_test.cc
          signal_groups_test.cc frame_visuals_test.cc planes_traces_test.cc trace_panel_test.cc
  LIBS lb_renders lb_models lb_run)

# In a sanitizer build (LB_SANITIZE): the overlay's font lookup alone, with LeakSanitizer on
# and no suppressions. bench/sanitize.supp suppresses leaks inside fontconfig, which belong to
# pango in PLplot's cairo driver; this test keeps that entry from hiding a leak of the bench's
# own fontconfig and FreeType use (renders/text.cc).
if(LB_SANITIZE)
  add_test(NAME renders_font_lookup_leaks_nothing
           COMMAND renders_test "A system font is found for the overlay text")
  set_tests_properties(renders_font_lookup_leaks_nothing PROPERTIES
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:halt_on_error=1;LSAN_OPTIONS=print_suppressions=0")
endif()
