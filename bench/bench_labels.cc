// labels throughput: samples per second at 224x224 with augmentation, reading the capture and
// writing every image and the manifest included (target: >= 300 samples/s on 2 cores).
#include <ctime>
#include <filesystem>

#include "bench.h"
#include "core/transform.h"
#include "io/grasp_file.h"
#include "labels/labels.h"
#include "testing/exact_box_capture.h"

namespace gf::bench {
namespace {

using testing::SyntheticBoxExemplar;
using testing::SyntheticCaptureSpec;
using testing::WriteSyntheticCapture;

bool BenchLabels(const BenchContext& c) {
  namespace fs = std::filesystem;
  const fs::path dir(c.work_dir);
  SyntheticCaptureSpec spec;
  spec.width = 640;
  spec.height = 480;
  spec.fx = 540;
  spec.steps = c.quick ? 8 : 72;
  WriteSyntheticCapture(dir / "capture", spec);
  const ExemplarFile e = SyntheticBoxExemplar(spec);
  WriteExemplarFile(dir / "exemplar.json", e);
  LabelsOptions o;
  o.size = 224;
  o.augment = 4;
  const std::clock_t cpu0 = std::clock();
  const LabelsResult r = MakeLabels(dir / "capture", dir / "exemplar.json", dir / "capture/truth/mesh.ply",
                                    dir / "labels", o, 1, c.threads);
  const double cpu_s = double(std::clock() - cpu0) / CLOCKS_PER_SEC;
  // The machine may be shared: CPU time per sample says what 2 idle cores would do.
  ReportFigure("labels CPU time per sample", 1e3 * cpu_s / r.samples, "ms");
  ReportFigure("labels samples per 2 CPU-seconds", 2.0 * r.samples / cpu_s, "samples");
  ReportFigure("labels views", static_cast<double>(r.views), "views");
  ReportFigure("labels samples", static_cast<double>(r.samples), "samples");
  return ReportFigure("labels throughput (224x224, augment 4)", r.samples / r.seconds, "samples/s", ">=", 300);
}

}  // namespace
GF_REGISTER_BENCH("labels", "labels: samples/s at 224x224 with augmentation and image writing", BenchLabels);
}  // namespace gf::bench
