# ui/viewer_headless: plantnerf-viewer --headless writes a PNG of the full UI; --mode nonsense
# fails with exit code 2 and names the option.
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
execute_process(COMMAND ${VIEWER} --headless --project ${OUT}/missing --mode u_ep --alpha 0.1
                --width 640 --height 400 --screenshot ${OUT}/shot.png
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT EXISTS ${OUT}/shot.png)
  message(FATAL_ERROR "headless screenshot failed (rc ${rc}): ${out} ${err}")
endif()
file(SIZE ${OUT}/shot.png size)
if(size LESS 5000)
  message(FATAL_ERROR "screenshot too small (${size} bytes): nothing drawn?")
endif()
execute_process(COMMAND ${VIEWER} --headless --mode nonsense --screenshot ${OUT}/bad.png
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--mode" OR EXISTS ${OUT}/bad.png)
  message(FATAL_ERROR "bad --mode: expected exit 2 naming --mode, got ${rc}: ${err}")
endif()
