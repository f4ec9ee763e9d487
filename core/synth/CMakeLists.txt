# plantnerf_synth: procedural plants (GT mesh, organ labels, traits), hand-held camera
# trajectories, region labels and a BVH ray caster. No OpenGL (render/synth_render renders them).
set(PLANTNERF_SYNTH_SRCS
  mesh_bvh.cc
  plant.cc
  plant_parts.cc
  raycast_render.cc
  region_rays.cc
  regions.cc
  texture.cc
  trajectory.cc)
set(PLANTNERF_SYNTH_DEPS plantnerf_util plantnerf_geometry)
# PLY/OBJ I/O lives in core/io (mesh_io.cc). Use plantnerf_io when it builds mesh_io.cc; until
# then compile mesh_io.cc here so synth stands alone.
set(_synth_io_has_mesh_io OFF)
if(TARGET plantnerf_io)
  get_target_property(_io_srcs plantnerf_io SOURCES)
  foreach(_s ${_io_srcs})
    if(_s MATCHES "mesh_io\\.cc$")
      set(_synth_io_has_mesh_io ON)
    endif()
  endforeach()
endif()
if(_synth_io_has_mesh_io)
  list(APPEND PLANTNERF_SYNTH_DEPS plantnerf_io)
else()
  list(APPEND PLANTNERF_SYNTH_SRCS ${PROJECT_SOURCE_DIR}/core/io/mesh_io.cc)
endif()
plantnerf_add_library(NAME plantnerf_synth
  SRCS ${PLANTNERF_SYNTH_SRCS}
  DEPS ${PLANTNERF_SYNTH_DEPS})
