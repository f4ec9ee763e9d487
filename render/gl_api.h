// The project's own OpenGL loader. No code links against libGL/libOpenGL: every GL call goes
// through function pointers loaded from the current context's GetProcAddress
// (OSMesaGetProcAddress, eglGetProcAddress or glfwGetProcAddress), so one binary can use any
// backend and the "-lOpenGL before -lOSMesa segfaults" trap cannot happen.
//
// Include this header instead of <GL/gl.h>. glFoo(...) names are macros for the loaded pointers
// (pn_glFoo), so ordinary GL code — including Dear ImGui's imgui_impl_opengl3.cpp compiled with
// IMGUI_IMPL_OPENGL_LOADER_CUSTOM — compiles unchanged.
#pragma once

#include <GL/glcorearb.h>

#include <string>

// Pointer declarations: extern PFNGLCLEARPROC pn_glClear; …
#define PN_GL_FUNCTION(name, upper) extern "C" PFNGL##upper##PROC pn_gl##name;
#include "render/gl_functions.inc"
#undef PN_GL_FUNCTION

// glClear → pn_glClear, …
#define glActiveTexture pn_glActiveTexture
#define glAttachShader pn_glAttachShader
#define glBindBuffer pn_glBindBuffer
#define glBindFramebuffer pn_glBindFramebuffer
#define glBindRenderbuffer pn_glBindRenderbuffer
#define glBindSampler pn_glBindSampler
#define glBindTexture pn_glBindTexture
#define glBindVertexArray pn_glBindVertexArray
#define glBlendEquation pn_glBlendEquation
#define glBlendEquationSeparate pn_glBlendEquationSeparate
#define glBlendFunc pn_glBlendFunc
#define glBlendFuncSeparate pn_glBlendFuncSeparate
#define glBlitFramebuffer pn_glBlitFramebuffer
#define glBufferData pn_glBufferData
#define glBufferSubData pn_glBufferSubData
#define glCheckFramebufferStatus pn_glCheckFramebufferStatus
#define glClear pn_glClear
#define glClearBufferfv pn_glClearBufferfv
#define glClearColor pn_glClearColor
#define glClearDepth pn_glClearDepth
#define glClipControl pn_glClipControl
#define glCompileShader pn_glCompileShader
#define glCreateProgram pn_glCreateProgram
#define glCreateShader pn_glCreateShader
#define glCullFace pn_glCullFace
#define glDeleteBuffers pn_glDeleteBuffers
#define glDeleteFramebuffers pn_glDeleteFramebuffers
#define glDeleteProgram pn_glDeleteProgram
#define glDeleteRenderbuffers pn_glDeleteRenderbuffers
#define glDeleteShader pn_glDeleteShader
#define glDeleteTextures pn_glDeleteTextures
#define glDeleteVertexArrays pn_glDeleteVertexArrays
#define glDepthFunc pn_glDepthFunc
#define glDepthMask pn_glDepthMask
#define glDetachShader pn_glDetachShader
#define glDisable pn_glDisable
#define glDisableVertexAttribArray pn_glDisableVertexAttribArray
#define glDrawArrays pn_glDrawArrays
#define glDrawBuffers pn_glDrawBuffers
#define glDrawElements pn_glDrawElements
#define glDrawElementsBaseVertex pn_glDrawElementsBaseVertex
#define glEnable pn_glEnable
#define glEnableVertexAttribArray pn_glEnableVertexAttribArray
#define glFinish pn_glFinish
#define glFlush pn_glFlush
#define glFramebufferRenderbuffer pn_glFramebufferRenderbuffer
#define glFramebufferTexture2D pn_glFramebufferTexture2D
#define glGenBuffers pn_glGenBuffers
#define glGenerateMipmap pn_glGenerateMipmap
#define glGenFramebuffers pn_glGenFramebuffers
#define glGenRenderbuffers pn_glGenRenderbuffers
#define glGenTextures pn_glGenTextures
#define glGenVertexArrays pn_glGenVertexArrays
#define glGetAttribLocation pn_glGetAttribLocation
#define glGetError pn_glGetError
#define glGetIntegerv pn_glGetIntegerv
#define glGetProgramInfoLog pn_glGetProgramInfoLog
#define glGetProgramiv pn_glGetProgramiv
#define glGetShaderInfoLog pn_glGetShaderInfoLog
#define glGetShaderiv pn_glGetShaderiv
#define glGetString pn_glGetString
#define glGetStringi pn_glGetStringi
#define glGetUniformLocation pn_glGetUniformLocation
#define glGetVertexAttribiv pn_glGetVertexAttribiv
#define glGetVertexAttribPointerv pn_glGetVertexAttribPointerv
#define glIsEnabled pn_glIsEnabled
#define glIsProgram pn_glIsProgram
#define glLineWidth pn_glLineWidth
#define glLinkProgram pn_glLinkProgram
#define glPixelStorei pn_glPixelStorei
#define glPointSize pn_glPointSize
#define glPolygonMode pn_glPolygonMode
#define glReadBuffer pn_glReadBuffer
#define glReadPixels pn_glReadPixels
#define glRenderbufferStorage pn_glRenderbufferStorage
#define glRenderbufferStorageMultisample pn_glRenderbufferStorageMultisample
#define glScissor pn_glScissor
#define glShaderSource pn_glShaderSource
#define glTexImage2D pn_glTexImage2D
#define glTexParameteri pn_glTexParameteri
#define glTexSubImage2D pn_glTexSubImage2D
#define glUniform1f pn_glUniform1f
#define glUniform1i pn_glUniform1i
#define glUniform2f pn_glUniform2f
#define glUniform3f pn_glUniform3f
#define glUniform4f pn_glUniform4f
#define glUniformMatrix3fv pn_glUniformMatrix3fv
#define glUniformMatrix4fv pn_glUniformMatrix4fv
#define glUseProgram pn_glUseProgram
#define glVertexAttribIPointer pn_glVertexAttribIPointer
#define glVertexAttribPointer pn_glVertexAttribPointer
#define glViewport pn_glViewport

namespace plantnerf::render {

// Looks up a GL entry point by name in the current context; nullptr when absent.
using GlGetProcAddress = void* (*)(const char* name);

// Loads every entry point of gl_functions.inc through `get_proc`. Returns false and lists the
// missing names in *missing (if not null) when any is absent. Called by Context::MakeCurrent.
bool LoadGlFunctions(GlGetProcAddress get_proc, std::string* missing = nullptr);

// True once LoadGlFunctions succeeded (for the context that is current).
bool GlFunctionsLoaded();

// "GL_INVALID_OPERATION" etc. for a glGetError code.
const char* GlErrorName(GLenum error);

}  // namespace plantnerf::render
