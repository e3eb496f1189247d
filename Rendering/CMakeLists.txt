# VTK adapters around the plain C++ cores in Core/.
set(classes
  vtkSortLastCompositeDrawer
  vtkSortLastCompositor
  vtkSortLastRasterizer
  vtkSortLastRenderPass
  )

vtk_module_add_module(SortLast::Rendering
  CLASSES ${classes}
  PRIVATE_HEADERS vtkSortLastControllerCommunicator.h)
# PUBLIC: the adapters take sortlast::ImageRGBAZ (Core/slImage.h) in their API.
vtk_module_link(SortLast::Rendering PUBLIC SortLastRenderingCore)
