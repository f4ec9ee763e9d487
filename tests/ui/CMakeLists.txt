if(TARGET plantnerf_ui)
  plantnerf_add_test(MODULE ui NAME app_state SRCS app_state_test.cc DEPS plantnerf_ui)
  plantnerf_add_test(MODULE ui NAME frame SRCS frame_test.cc DEPS plantnerf_ui TIMEOUT 120)
  plantnerf_add_test(MODULE ui NAME stage_runner SRCS stage_runner_test.cc DEPS plantnerf_ui TIMEOUT 60)
  plantnerf_add_test(MODULE ui NAME scene SRCS scene_test.cc DEPS plantnerf_ui TIMEOUT 120)
  plantnerf_add_test(MODULE ui NAME live_training SRCS live_training_test.cc DEPS plantnerf_ui TIMEOUT 240)
  plantnerf_add_test(MODULE ui NAME preview SRCS preview_test.cc DEPS plantnerf_ui TIMEOUT 120)
  plantnerf_add_test(MODULE ui NAME live_project SRCS live_project_test.cc DEPS plantnerf_ui TIMEOUT 300)
  if(TARGET plantnerf-viewer)
    # The real binary: headless screenshot, a bad mode is a clear error, a GLFW window under xvfb.
    add_test(NAME ui/viewer_headless COMMAND ${CMAKE_COMMAND}
      -DVIEWER=$<TARGET_FILE:plantnerf-viewer> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/viewer_headless
      -P ${CMAKE_CURRENT_SOURCE_DIR}/viewer_headless_test.cmake)
    find_program(XVFB_RUN xvfb-run)
    if(XVFB_RUN)
      add_test(NAME ui/viewer_xvfb COMMAND ${XVFB_RUN} -a $<TARGET_FILE:plantnerf-viewer>
        --project ${CMAKE_CURRENT_BINARY_DIR}/no-such-project --frames 3 --exit)
      set_tests_properties(ui/viewer_xvfb PROPERTIES TIMEOUT 60
        PASS_REGULAR_EXPRESSION "viewer: 3 frames")
    endif()
  endif()
endif()
