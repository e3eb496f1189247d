<ServerManagerConfiguration>
  <ProxyGroup name="views">
    <RenderViewProxy name="SortLastRenderView" class="vtkSortLastRenderView"
        label="SortLast Render View"
        processes="client|renderserver|dataserver"
        base_proxygroup="views" base_proxyname="RenderView">
      <Documentation
        short_help="Render view drawn by SortLast's software rasterizer and z-compositor."
        long_help="A render view whose frames are rasterized in software on every rank and merged by SortLast's own z-compositor instead of OpenGL and IceT.">
        Every rank rasterizes its own opaque geometry in software (scanline
        z-buffer, flat, Gouraud or Phong shading) and SortLast's pairwise
        z-compositor merges the ranks' images (sort-last-full or
        sort-last-sparse). IceT takes no part in this view's frames; other
        views keep it. The view always renders where the data is: in
        client-server mode the server ranks render and the image is delivered
        to the client, whatever the geometry size. Translucent actors and
        volumes are not drawn by this view; text, scalar bars and orientation
        axes are drawn over the composite as in the stock view.
      </Documentation>
      <IntVectorProperty name="CompositingAlgorithm" command="SetCompositingAlgorithm"
        number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry text="Pairwise Tree" value="0"/>
          <Entry text="Binary Swap" value="1"/>
          <Entry text="Dynamic Pairing" value="2"/>
          <Entry text="Direct Send" value="3"/>
        </EnumerationDomain>
        <Documentation>
          How the ranks' images are merged. Pairwise Tree: each rank paired
          with its neighbour, ceil(log2 P) rounds, result on the root. Binary
          Swap: each round exchanges half of the region still owned, then a
          gather to the root. Dynamic Pairing: ranks are paired in the order
          they finish rasterizing, so a slow rank does not stall the others.
          Direct Send: one all-to-all round, each rank merging its own share
          of the image (fewest bytes with sparse images). All give the same
          image for any number of ranks.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="SparseCompositing" command="SetSparseCompositing"
        number_of_elements="1" default_values="1">
        <BooleanDomain name="bool"/>
        <Documentation>
          Send only active pixels (a bounding rectangle and runs of background
          pixels) instead of whole images. Same image, fewer bytes when most
          of the screen is background.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="Shading" command="SetShading"
        number_of_elements="1" default_values="1">
        <EnumerationDomain name="enum">
          <Entry text="Flat" value="0"/>
          <Entry text="Gouraud" value="1"/>
          <Entry text="Phong" value="2"/>
        </EnumerationDomain>
        <Documentation>
          Flat: one colour per triangle (fastest). Gouraud: lighting per
          vertex, interpolated (default). Phong: lighting per pixel from
          interpolated normals (closest to the OpenGL view, slowest).
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="LoadBalancing" command="SetLoadBalancing"
        number_of_elements="1" default_values="0">
        <BooleanDomain name="bool"/>
        <Documentation>
          Before rasterizing, spread the triangles so every rank holds the
          same number (the seed's distributed triangle buffer). Helps when
          ranks hold very unequal shares; costs the exchange every frame.
          FrameStatistics shows triangles per rank before and after.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="RasterizerThreads" command="SetNumberOfRasterizerThreads"
        number_of_elements="1" default_values="0" panel_visibility="advanced">
        <IntRangeDomain name="range" min="0" max="256"/>
        <Documentation>
          Rasterizer threads on each rank; 0 uses every core.
        </Documentation>
      </IntVectorProperty>
      <StringVectorProperty name="RankImageDirectory" command="SetRankImageDirectory"
        number_of_elements="1" default_values="" panel_visibility="advanced">
        <Documentation>
          When set, every frame writes each rank's local image
          (rankN.png) and the composite (composite.png) into this directory
          on the machine where the ranks run. Empty: nothing is written.
        </Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="StencilCapable" command="SetStencilCapable" override="1"
        number_of_elements="1" default_values="0" panel_visibility="never">
        <BooleanDomain name="bool"/>
        <Documentation>
          Whether the view's window has a stencil buffer. Off here (the stock
          view's default is on): the composite is drawn in software, and
          without a stencil the window's depth is 32-bit normalized, which
          OpenGL takes as it is, while its 24-bit depth + stencil must be
          converted pixel by pixel (0.8-0.9 ms against 0.3 ms for a 470x474
          composite). Turn it on for OpenGL props drawn over the composite
          that need a stencil.
        </Documentation>
      </IntVectorProperty>
      <StringVectorProperty name="FrameStatistics" command="GetFrameStatistics"
        information_only="1" panel_visibility="never">
        <SimpleStringInformationHelper/>
        <Documentation>
          JSON statistics of the last frame: ranks, algorithm, sparse,
          total_ms and, as lists indexed by rank, triangles, raster_ms,
          composite_ms, bytes_sent, bytes_received and messages. Read it from
          Python after Render() with view.UpdatePropertyInformation() and
          view.FrameStatistics.
        </Documentation>
      </StringVectorProperty>
      <StringVectorProperty name="ParallelSynchronizer" command="GetParallelSynchronizerClassName"
        information_only="1" panel_visibility="never">
        <SimpleStringInformationHelper/>
        <Documentation>
          Class of the parallel synchronizer in this view's path ("none" on
          one rank). Never an IceT class: tests read it to check that.
        </Documentation>
      </StringVectorProperty>
    </RenderViewProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
