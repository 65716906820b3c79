# The G-buffer pass: the scene rasterised through a GL backend.
add_library(aofield_gbuffer STATIC gbuffer_renderer.cpp)
target_link_libraries(aofield_gbuffer PUBLIC aofield_base aofield_gl)
