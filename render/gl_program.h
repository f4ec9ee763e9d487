// Shader programs shared by the renderers (rasterizer, scene renderer): compile and link GLSL
// 3.30 core sources, with the driver's log in the error when they fail.
#pragma once

namespace plantnerf::render {

// Compiles `vertex` and `fragment` GLSL sources and links them into a program (the shader objects
// are deleted once linked). Needs a current context and the loaded GL API. Throws UserError naming
// `name` with the driver's info log when a shader does not compile or the program does not link.
unsigned LinkProgram(const char* vertex, const char* fragment, const char* name);

}  // namespace plantnerf::render
