# render/: OpenGL context backends (GLFW window, OSMesa, EGL surfaceless), colormaps, drawing and
# the offscreen rasteriser used by core/synth. Filled in by the synth/render issue.
