# aofield_report: the error-against-time sweep behind `aofield report`.
add_library(aofield_report STATIC decal_study.cpp heatmap.cpp report.cpp)
target_link_libraries(aofield_report PUBLIC aofield_apply aofield_bake aofield_gbuffer aofield_measure
                      PRIVATE PkgConfig::STB)
target_compile_definitions(aofield_report PRIVATE AOFIELD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
