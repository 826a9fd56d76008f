# The interactive viewer: a GUI-free model (tilecast_viewer_model), the network link
# (tilecast_viewer_net), and the window (tilecast_viewer_ui: GLFW, OpenGL 3.3, Dear ImGui), which
# is built when its packages are there (TILECAST_BUILD_VIEWER).

add_library(tilecast_viewer_model STATIC
  model/annotations.cpp
  model/frame_view.cpp
  model/gestures.cpp
  model/orbit_view.cpp
  model/script.cpp
  model/session.cpp
  model/tf_model.cpp
  model/view_stats.cpp
  model/volume_info.cpp)
target_include_directories(tilecast_viewer_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tilecast_viewer_model
  PUBLIC tilecast::engine tilecast::transport nlohmann_json::nlohmann_json
  PRIVATE tilecast_flags)

add_library(tilecast_viewer_net STATIC net/server_link.cpp)
target_link_libraries(tilecast_viewer_net PUBLIC tilecast_viewer_model Threads::Threads PRIVATE tilecast_flags)

if(NOT TILECAST_BUILD_VIEWER)
  return()
endif()

# Debian ships Dear ImGui's GLFW and OpenGL 3 backends as example sources, possibly gzipped.
set(TILECAST_IMGUI_BACKENDS_DIR "/usr/share/doc/libimgui-dev/examples/backends" CACHE PATH
    "Folder holding imgui_impl_glfw.cpp and imgui_impl_opengl3.cpp (or .cpp.gz)")
set(backend_sources)
foreach(name imgui_impl_glfw imgui_impl_opengl3)
  set(plain "${TILECAST_IMGUI_BACKENDS_DIR}/${name}.cpp")
  if(EXISTS "${plain}")
    list(APPEND backend_sources "${plain}")
  elseif(EXISTS "${plain}.gz")
    set(out "${CMAKE_CURRENT_BINARY_DIR}/imgui_backends/${name}.cpp")
    file(MAKE_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/imgui_backends")
    execute_process(COMMAND gzip -dc "${plain}.gz" OUTPUT_FILE "${out}" RESULT_VARIABLE rc)
    if(NOT rc EQUAL 0)
      message(FATAL_ERROR "cannot unpack ${plain}.gz")
    endif()
    list(APPEND backend_sources "${out}")
  else()
    message(FATAL_ERROR "TILECAST_BUILD_VIEWER: ${name}.cpp not found in ${TILECAST_IMGUI_BACKENDS_DIR} "
                        "(set TILECAST_IMGUI_BACKENDS_DIR)")
  endif()
endforeach()

# The backends are third-party code: built apart, without our warnings.
add_library(tilecast_imgui_backends STATIC ${backend_sources})
target_include_directories(tilecast_imgui_backends SYSTEM PUBLIC /usr/include/imgui /usr/include/imgui/backends)
target_link_libraries(tilecast_imgui_backends PUBLIC PkgConfig::IMGUI PkgConfig::GLFW OpenGL::GL ${CMAKE_DL_LIBS})
# Under -DTILECAST_SANITIZE their out-of-bounds reports do not abort, so that a known bug of Debian's
# Dear ImGui 1.86 can be suppressed (tests/sanitizers/ubsan.supp says which); the rest still abort.
if(TILECAST_SANITIZE)
  target_compile_options(tilecast_imgui_backends PRIVATE -fsanitize-recover=bounds)
endif()

add_library(tilecast_viewer_ui STATIC
  ui/app_files.cpp
  ui/gl_frame.cpp
  ui/overlays.cpp
  ui/panels.cpp
  ui/script_runner.cpp
  ui/tf_editor.cpp
  ui/viewer_app.cpp
  ui/viewer_window.cpp)
target_link_libraries(tilecast_viewer_ui PUBLIC tilecast_viewer_net PRIVATE tilecast_imgui_backends tilecast_flags)
target_compile_definitions(tilecast_viewer_ui INTERFACE TILECAST_HAVE_VIEWER=1)
