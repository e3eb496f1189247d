<ServerManagerConfiguration>
  <ProxyGroup name="sources">
    <SourceProxy name="SortLastDemoScene" class="vtkSortLastDemoScene" label="SortLast Demo Scene">
      <Documentation
        long_help="Generated random close-packed atoms (the SortLast default scene)."
        short_help="Random close-packed atoms.">
        Generates atoms the way the PDB reader emits them: points with a
        "radius" array (Angstrom), an "atom_type" array (atomic number) and a
        vertex per atom, by random sequential addition of H, C, N, O and S
        atoms in a cube. Deterministic in Seed; needs no download. In parallel
        each rank gets one x-slab holding an equal share of the atoms.
      </Documentation>
      <IntVectorProperty name="NumberOfAtoms" command="SetNumberOfAtoms"
        number_of_elements="1" default_values="2232">
        <IntRangeDomain name="range" min="0" max="50000000"/>
        <Documentation>Atoms over all ranks. 2232 atoms make about 500,000
          triangles as 224-triangle spheres.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="Seed" command="SetSeed" number_of_elements="1" default_values="1">
        <Documentation>Seed of the random generator: the same seed gives the
          same atoms on every machine.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="PackingFraction" command="SetPackingFraction"
        number_of_elements="1" default_values="0.3">
        <DoubleRangeDomain name="range" min="0.01" max="0.35"/>
        <Documentation>Sphere volume over box volume; random sequential
          addition jams near 0.38.</Documentation>
      </DoubleVectorProperty>
    </SourceProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
