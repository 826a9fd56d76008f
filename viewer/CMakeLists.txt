# The interactive viewer (GLFW + OpenGL + Dear ImGui) arrives with the transport.
message(STATUS "tilecast: the viewer is not built yet")
