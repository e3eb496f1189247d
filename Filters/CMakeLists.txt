# VTK adapters around the plain C++ cores in Core/.
set(classes
  vtkSortLastDemoScene
  vtkSortLastIsosurface
  vtkSortLastMolecularSpheres)

vtk_module_add_module(SortLast::Filters
  CLASSES ${classes})
vtk_module_link(SortLast::Filters PRIVATE SortLastFiltersCore)
