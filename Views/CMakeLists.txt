set(classes
  vtkSortLastClientServerSynchronizedRenderers
  vtkSortLastRenderView
  vtkSortLastSynchronizedRenderer)

vtk_module_add_module(SortLast::Views
  CLASSES ${classes})
