# One XML file per feature, so each proxy's documentation sits next to no other.
set(sortlast_xmls
  ${CMAKE_CURRENT_SOURCE_DIR}/SortLastDemoScene.xml
  ${CMAKE_CURRENT_SOURCE_DIR}/MarchingCubesIsosurface.xml
  ${CMAKE_CURRENT_SOURCE_DIR}/MolecularSpheres.xml
  ${CMAKE_CURRENT_SOURCE_DIR}/SortLastRenderView.xml)

set(sortlast_module_files
  ${CMAKE_CURRENT_SOURCE_DIR}/../Filters/vtk.module
  ${CMAKE_CURRENT_SOURCE_DIR}/../Rendering/vtk.module
  ${CMAKE_CURRENT_SOURCE_DIR}/../Views/vtk.module)
set(sortlast_modules
  SortLast::Filters
  SortLast::Rendering
  SortLast::Views)

paraview_add_plugin(SortLast
  REQUIRED_ON_CLIENT
  REQUIRED_ON_SERVER
  VERSION "${PROJECT_VERSION}"
  MODULES ${sortlast_modules}
  MODULE_FILES ${sortlast_module_files}
  SERVER_MANAGER_XML ${sortlast_xmls})
