# One static library per stage: plantnerf_<module>. Dependencies are one-way, in the order below
# (PLANTNERF_CORE_MODULES in the top-level CMakeLists.txt; docs/architecture.md). A module folder is picked up as soon as it has a CMakeLists.txt.
foreach(module ${PLANTNERF_CORE_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
