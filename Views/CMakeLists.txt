set(classes
  vtkSortLastClientServerSynchronizedRenderers
  vtkSortLastHardwareSelector
  vtkSortLastRenderView
  vtkSortLastSynchronizedRenderer)

vtk_module_add_module(SortLast::Views
  CLASSES ${classes})
