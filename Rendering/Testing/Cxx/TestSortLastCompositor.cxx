// vtkSortLastCompositor under mpirun (NP 1..4 and 7): every rank builds all
// ranks' images from the same deterministic generator
// (Rendering/Core/Testing/TestCompositorScene.h), composites its own, and
// rank 0 compares the result with the serial nearest-depth reference BIT FOR
// BIT, for every algorithm, full and sparse, on odd sizes (1x1, 997x1,
// 509x503, 200x150), random empty ranks and an empty root, and with
// staggered arrivals. Then: image sizes disagreeing on one rank must make
// Composite() return false on every rank (no deadlock: the harness timeout
// would fail us), and the ranks' byte counts must add up (sent == received).
// No display is needed.
#include "vtkMPIController.h"
#include "vtkNew.h"
#include "vtkSortLastCompositor.h"

#include "TestCompositorScene.h"
#include "slZMerge.h"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>

namespace
{
int Failures = 0;
void Check(bool ok, const char* what, int rank)
{
  if (!ok)
  {
    ++Failures;
    std::printf("rank %d: FAILED: %s\n", rank, what);
  }
}
}

int TestSortLastCompositor(int argc, char* argv[])
{
  vtkNew<vtkMPIController> controller;
  controller->Initialize(&argc, &argv);
  vtkMultiProcessController::SetGlobalController(controller);
  const int rank = controller->GetLocalProcessId();
  const int P = controller->GetNumberOfProcesses();

  vtkNew<vtkSortLastCompositor> compositor;
  Check(compositor->GetController() == controller.Get(), "default controller is the global one", rank);

  const int sizes[][2] = { { 1, 1 }, { 997, 1 }, { 509, 503 }, { 200, 150 } };
  const unsigned char bg[4] = { 5, 6, 7, 8 };
  compositor->SetBackgroundColor(5, 6, 7, 8);
  int frames = 0;
  for (const auto& wh : sizes)
  {
    for (int scenario = 0; scenario < 3; ++scenario)
    {
      sortlast::test::SceneParams p;
      p.Width = wh[0];
      p.Height = wh[1];
      p.Ranks = P;
      p.Seed = static_cast<unsigned>(wh[0] * 31 + scenario);
      p.Spheres = wh[0] * wh[1] > 1000 ? 50 : 5;
      p.RadiusFraction = wh[1] == 1 || wh[0] == 1 ? 3.0 : 0.07;
      p.Empty.assign(static_cast<std::size_t>(P), 0);
      if (scenario == 1)
      {
        for (int r = 0; r < P; ++r)
        {
          p.Empty[static_cast<std::size_t>(r)] = (r * 7 + 3) % 3 == 0;
        }
      }
      else if (scenario == 2)
      {
        p.Empty[0] = 1; // the root draws nothing
      }
      const auto spheres = sortlast::test::MakeSpheres(p);
      std::vector<sortlast::ImageRGBAZ> all(static_cast<std::size_t>(P));
      for (int r = 0; r < P; ++r)
      {
        sortlast::test::RenderRank(p, spheres, r, all[static_cast<std::size_t>(r)]);
      }
      sortlast::ImageRGBAZ reference;
      sortlast::test::ReferenceComposite(all, bg, reference);

      for (int algorithm = 0; algorithm < 4; ++algorithm)
      {
        // full, sparse, sparse + bounds hint, sparse with BoundedResult (no hint)
        for (int sparse = 0; sparse < 4; ++sparse)
        {
          compositor->SetAlgorithm(algorithm);
          compositor->SetSparse(sparse != 0);
          compositor->SetBoundedResult(sparse == 3);
          sortlast::ImageRGBAZ mine = all[static_cast<std::size_t>(rank)];
          if (sparse == 2)
          {
            // As a renderer that cleared to the background would give it:
            // inactive pixels (bg, 1.0f), Bounds = the exact active rectangle.
            for (std::size_t i = 0; i < mine.NumberOfPixels(); ++i)
            {
              if (!sortlast::DepthIsActive(mine.Depth[i]))
              {
                mine.Depth[i] = 1.0f;
                std::memcpy(&mine.Color[4 * i], bg, 4);
              }
            }
            mine.ComputeBounds(bg);
            Check(mine.Bounds.Known, "bounds hint computed", rank);
          }
          if (algorithm == vtkSortLastCompositor::DYNAMIC_PAIRING && scenario == 0)
          {
            // staggered arrivals, a different order per frame
            std::this_thread::sleep_for(std::chrono::milliseconds(((rank + frames) % P) * 3));
          }
          const bool ok = compositor->Composite(mine);
          ++frames;
          char what[160];
          std::snprintf(what, sizeof(what), "%dx%d scenario %d algorithm %d sparse %d: returned true",
            wh[0], wh[1], scenario, algorithm, sparse);
          Check(ok, what, rank);
          if (rank == 0 && sparse == 3)
          {
            // The result's rectangle: every pixel outside it inactive (the
            // background by definition); filled in, the reference.
            Check(mine.Bounds.Known && mine.Bounds.InsideCanonical, "bounded result carries bounds", rank);
            bool outside = true;
            for (int y = 0; y < mine.Height; ++y)
            {
              for (int x = 0; x < mine.Width; ++x)
              {
                if (x < mine.Bounds.X0 || x >= mine.Bounds.X1 || y < mine.Bounds.Y0 || y >= mine.Bounds.Y1)
                {
                  outside = outside &&
                    !sortlast::DepthIsActive(mine.Depth[static_cast<std::size_t>(y) * mine.Width + x]);
                }
              }
            }
            Check(outside, "bounded result: nothing active outside its rectangle", rank);
            mine.FillOutsideBounds();
          }
          if (rank == 0)
          {
            std::snprintf(what, sizeof(what), "%dx%d scenario %d algorithm %d sparse %d: bit-exact",
              wh[0], wh[1], scenario, algorithm, sparse);
            Check(sortlast::test::SameBytes(mine, reference), what, rank);
          }
          // Byte accounting adds up over the ranks.
          vtkTypeInt64 local[2] = { compositor->GetBytesSent(), compositor->GetBytesReceived() };
          vtkTypeInt64 total[2] = { 0, 0 };
          controller->AllReduce(local, total, 2, vtkCommunicator::SUM_OP);
          Check(total[0] == total[1], "bytes sent == bytes received over all ranks", rank);
          if (P == 1)
          {
            Check(local[0] == 0 && compositor->GetMessagesSent() == 0, "one process sends nothing", rank);
          }
        }
      }
    }
  }

  // Sizes disagreeing on the last rank (P > 1) or inconsistent buffers on
  // rank 0 (any P): false everywhere, no deadlock.
  for (int kind = 0; kind < 2; ++kind)
  {
    if (kind == 0 && P == 1)
    {
      continue;
    }
    for (int algorithm = 0; algorithm < 4; ++algorithm)
    {
      for (int sparse = 0; sparse < 2; ++sparse)
      {
        compositor->SetAlgorithm(algorithm);
        compositor->SetSparse(sparse != 0);
        sortlast::ImageRGBAZ im;
        im.Resize(32, 16);
        const unsigned char c[4] = { 1, 2, 3, 4 };
        im.Clear(c, 0.5f);
        if (kind == 0 && rank == P - 1)
        {
          im.Resize(33, 16);
        }
        if (kind == 1 && rank == 0)
        {
          im.Depth.resize(3);
        }
        std::printf("rank %d: (an error message about sizes is expected next)\n", rank);
        const bool ok = compositor->Composite(im);
        Check(!ok, "size mismatch returns false on every rank", rank);
      }
    }
  }

  // Everyone agrees on the verdict.
  int local = Failures, total = 0;
  controller->AllReduce(&local, &total, 1, vtkCommunicator::SUM_OP);
  if (rank == 0)
  {
    std::printf("%d frames per rank, %d failures over %d ranks\n", frames, total, P);
  }
  controller->Finalize();
  return total == 0 ? 0 : 1;
}

int main(int argc, char* argv[])
{
  return TestSortLastCompositor(argc, argv);
}
