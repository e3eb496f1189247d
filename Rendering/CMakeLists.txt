# VTK adapters around the plain C++ cores in Core/.
set(classes
  )

vtk_module_add_module(SortLast::Rendering
  CLASSES ${classes})
vtk_module_link(SortLast::Rendering PRIVATE SortLastRenderingCore)
