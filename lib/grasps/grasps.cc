// PlanGrasps: sampling, annealing, polish, suppression, robustness (see grasps.h).
#include "grasps/grasps.h"

#include <nlopt.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include "core/error.h"
#include "core/parallel.h"
#include "core/random.h"
#include "core/rng_streams.h"
#include "core/surface_sampling.h"
#include "core/transform.h"

namespace gf {

void AnnealOptions::Serialize(OptionsVisitor* v) {
  v->Visit("starts", &starts, "annealing runs from the best distinct samples", AtLeast(0));
  v->Visit("steps", &steps, "steps per run", AtLeast(1));
  v->Visit("t0", &t0, "initial temperature", Above(0));
  v->Visit("cooling", &cooling, "c in T(k) = t0 exp(-c k^(1/6))", Above(0));
  v->Visit("step_m", &step_m, "neighbour translation step at T = 1 (m)", Above(0));
  v->Visit("step_deg", &step_deg, "neighbour rotation step at T = 1 (deg)", Above(0));
  v->Visit("accept_scale", &accept_scale, "energy scale of the acceptance test (epsilon units)", Above(0));
  v->Visit("polish", &polish, "NLopt BOBYQA polish of each run's best pose");
  v->Visit("polish_evaluations", &polish_evaluations, "objective evaluations per polish", AtLeast(1));
  v->Visit("polish_m", &polish_m, "polish bounds: +- translation (m)", Above(0));
  v->Visit("polish_deg", &polish_deg, "polish bounds: +- rotation (deg)", Above(0));
}

std::string AnnealOptions::Check() const { return CheckOptionRanges(*this); }

void TargetSeedOptions::Serialize(OptionsVisitor* v) {
  v->Visit("samples", &samples, "tool poses drawn in each target's region", AtLeast(1));
  v->Visit("count", &count, "grasps kept per target (at most)", AtLeast(1));
  v->Visit("anneal_starts", &anneal_starts, "annealing runs from the best of them (anneal's schedule)", AtLeast(0));
}

std::string TargetSeedOptions::Check() const { return CheckOptionRanges(*this); }

void GraspPlanOptions::Serialize(OptionsVisitor* v) {
  v->Visit("count", &count, "grasps returned (at most)", AtLeast(1));
  v->Visit("antipodal_samples", &antipodal_samples, "surface points for antipodal sampling", AtLeast(0));
  v->Visit("approach_samples", &approach_samples,
           "approach directions aimed at the centre, besides the object's 6 axes", AtLeast(0));
  v->Visit("rotations", &rotations, "rotations about the grasp or approach axis per sample", AtLeast(1));
  v->Visit("depths_m", &depths_m, "antipodal: tool origin offsets along the approach from the contacts' midpoint (m)", Finite());
  v->Visit("approach_depths_m", &approach_depths_m, "approach sampling: tool origin below the first surface hit (m)", Finite());
  v->VisitEnum("collision", &collision, "object collision test: sat (exact box-triangle SAT over Bullet's BVH) or gjk (Bullet contactPairTest)", kGraspCollisionNames);
  v->Visit("close_step_m", &close_step_m, "closing step of a pad (m), below the pad thickness", Above(0));
  v->Visit("contact_tolerance_m", &contact_tolerance_m, "bisection tolerance of a pad's contact (m)", Above(0));
  v->Visit("pad_clearance_m", &pad_clearance_m, "the pads stop this far before the bisected contact (m)", InRangeBelow(0, 0.0005));
  v->Visit("pad_compliance_m", &pad_compliance_m, "contact patch: the surface within this depth of the pad's face at first touch (m)", InRangeBelow(0, 0.02));
  v->Visit("approach_check_m", &approach_check_m, "the open gripper must be free along its approach from this far back (m); 0 = off", InRange(0, 1));
  v->Visit("table", &table, "collide with the table plane under the mesh's lowest vertex");
  v->Visit("table_clearance_m", &table_clearance_m, "the table sits this far below the lowest vertex (m)", AtLeast(0));
  v->Visit("min_width_m", &min_width_m, "narrower contacts are rejected (m)", AtLeast(0));
  v->Visit("cone_edges", &cone_edges, "friction cone facets per contact", AtLeast(3));
  v->Visit("torsion_m", &torsion_m, "soft finger: |torsion| <= torsion_m * mu * normal force (m)", AtLeast(0));
  v->Visit("require_force_closure", &require_force_closure, "return force-closure grasps only");
  v->Visit("nms_translation_m", &nms_translation_m, "grasps closer than this (m) ...", AtLeast(0));
  v->Visit("nms_rotation_deg", &nms_rotation_deg, "... and this (deg) are the same grasp", AtLeast(0));
  v->Visit("robust_samples", &robust_samples, "pose perturbations for the robust epsilon", AtLeast(0));
  v->Visit("robust_sigma_m", &robust_sigma_m, "their translation sigma (m)", AtLeast(0));
  v->Visit("robust_sigma_deg", &robust_sigma_deg, "their rotation sigma (deg)", AtLeast(0));
  v->Visit("anneal", &anneal, "simulated annealing and polish");
  v->Visit("target", &target,
           "target-seeded planning, where a category rule's region holds no planned grasp (grasps --category)");
}

std::string GraspPlanOptions::Check() const {
  if (auto why = CheckOptionRanges(*this); !why.empty()) return why;
  if (depths_m.empty() || approach_depths_m.empty()) return "depths_m and approach_depths_m must not be empty";
  if (!(contact_tolerance_m < close_step_m)) return "contact_tolerance_m must be < close_step_m";
  return {};
}

double GraspTranslationDistance(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}

double GraspRotationDistance(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  // A parallel-jaw gripper turned half a turn about its approach axis is the same grasp.
  const Eigen::Matrix3d flip = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return std::min(RotationAngle(a.linear(), b.linear()), RotationAngle(a.linear(), b.linear() * flip));
}

namespace {

constexpr double kDeg = M_PI / 180.0;

// The tool frame (in the object frame) at `origin` with approach z and closing y (made orthonormal).
Eigen::Isometry3d ToolFrame(const Eigen::Vector3d& origin, const Eigen::Vector3d& z_in, const Eigen::Vector3d& y_in) {
  const Eigen::Vector3d z = z_in.normalized();
  const Eigen::Vector3d y = (y_in - y_in.dot(z) * z).normalized();
  Eigen::Isometry3d T_obj_grasp = Eigen::Isometry3d::Identity();
  T_obj_grasp.linear().col(0) = y.cross(z);
  T_obj_grasp.linear().col(1) = y;
  T_obj_grasp.linear().col(2) = z;
  T_obj_grasp.translation() = origin;
  return T_obj_grasp;
}

// A deterministic vector perpendicular to `a`: an object axis where one fits, so that axis-aligned
// samples close along object axes exactly.
Eigen::Vector3d Perpendicular(const Eigen::Vector3d& a) {
  Eigen::Vector3d best = Eigen::Vector3d::UnitX();
  double best_dot = 2;
  for (const Eigen::Vector3d& e : std::array<Eigen::Vector3d, 3>{Eigen::Vector3d(Eigen::Vector3d::UnitX()), Eigen::Vector3d(Eigen::Vector3d::UnitY()), Eigen::Vector3d(Eigen::Vector3d::UnitZ())}) {
    const double d = std::abs(e.dot(a));
    if (d < best_dot - 1e-9) {
      best_dot = d;
      best = e;
    }
  }
  return (best - best.dot(a) * a).normalized();
}

// The pose moved by x = (translation, rotation vector), expressed in its own tool frame.
Eigen::Isometry3d Perturb(const Eigen::Isometry3d& T_obj_grasp, const double* x) {
  Eigen::Isometry3d T_grasp_moved = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d r(x[3], x[4], x[5]);
  const double a = r.norm();
  if (a > 0) T_grasp_moved.linear() = Eigen::AngleAxisd(a, r / a).toRotationMatrix();
  T_grasp_moved.translation() = Eigen::Vector3d(x[0], x[1], x[2]);
  return T_obj_grasp * T_grasp_moved;
}

bool Better(const GraspCandidate& a, const GraspCandidate& b) { return a.score() > b.score(); }

struct Sample {
  Eigen::Isometry3d T_obj_grasp;
  const char* by;  ///< the sampler, GraspCandidate::found_by
};

// ---------------------------------------------------------------------------------------------
// 1. Samples

/// Two surface points facing each other across the object, and the sample's phase about their axis.
struct AntipodalPair {
  Eigen::Vector3d p, q;
  double phase;
  bool ok = false;
};

/// For each of options.antipodal_samples surface points, the opposite surface along either normal
/// direction (within the stroke, at least min_width_m away, the closing axis inside the far contact's
/// friction cone). Each point draws from its own generator, so the pairs do not depend on the thread
/// count. *narrowest_m: the closest opposite surface seen (+inf when none).
std::vector<std::array<AntipodalPair, 2>> FindAntipodalPairs(const GraspEvaluator& eval, const SurfaceSampler& sampler,
                                                            const GripperModel& gripper, const GraspPlanOptions& opts,
                                                            uint64_t seed, int threads, double* narrowest_m) {
  const double W = gripper.stroke_max_m;
  const double cone_cos = std::cos(std::atan(gripper.friction));
  const int n_anti = opts.antipodal_samples;
  std::vector<std::array<AntipodalPair, 2>> pairs(n_anti);
  std::vector<double> narrowest(n_anti, std::numeric_limits<double>::infinity());
  ParallelFor(n_anti, threads, [&](size_t i) {
    Rng rng(seed, {stream::kGraspAntipodalSample, i});
    const SurfacePoint sp = sampler.Draw(&rng, TrianglePoint::kFold);
    const Eigen::Vector3d p = sp.p, n = sp.n;
    const double phase = rng.Uniform(0, 2 * M_PI);
    // Both directions along the normal: a soup's winding says nothing about inside and outside.
    for (int s = 0; s < 2; ++s) {
      const Eigen::Vector3d dir = s == 0 ? Eigen::Vector3d(-n) : n;
      Eigen::Vector3d nq;
      const double t = eval.RayCast(p, dir, 1e-5, W, &nq);
      if (t < 0) continue;
      narrowest[i] = std::min(narrowest[i], t);
      if (t < opts.min_width_m) continue;
      // The closing axis must lie in the friction cone at the far contact (at p it is the normal).
      if (std::abs(nq.dot(dir)) < cone_cos) continue;
      pairs[i][s] = AntipodalPair{p, p + t * dir, phase, true};
    }
  });
  *narrowest_m = std::numeric_limits<double>::infinity();
  for (double x : narrowest) *narrowest_m = std::min(*narrowest_m, x);
  return pairs;
}

/// Each pair closed along its axis from `rotations` approach directions about it, at each depth.
std::vector<Sample> AntipodalSamples(const std::vector<std::array<AntipodalPair, 2>>& pairs,
                                     const GraspPlanOptions& opts) {
  std::vector<Sample> samples;
  for (const auto& both : pairs) {
    for (const AntipodalPair& pr : both) {
      if (!pr.ok) continue;
      const Eigen::Vector3d y = (pr.q - pr.p).normalized();
      const Eigen::Vector3d c = 0.5 * (pr.p + pr.q);
      const Eigen::Vector3d u = Perpendicular(y), v = y.cross(u);
      for (int r = 0; r < opts.rotations; ++r) {
        const double phi = pr.phase + 2 * M_PI * r / opts.rotations;
        const Eigen::Vector3d z = std::cos(phi) * u + std::sin(phi) * v;
        for (double d : opts.depths_m) samples.push_back({ToolFrame(c + d * z, z, y), "antipodal"});
      }
    }
  }
  return samples;
}

/// Approach directions aimed at the centre: the object's six axes first (exact, so that box-like
/// objects get their axis-aligned grasps, "axis"), then uniform directions ("approach"); the tool
/// origin at each depth below the first surface hit, closing directions over half a turn.
void AddApproachSamples(const GraspEvaluator& eval, const GraspPlanOptions& opts, uint64_t seed,
                        std::vector<Sample>* samples) {
  std::vector<Eigen::Vector3d> dirs = {-Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(),
                                       Eigen::Vector3d::UnitY(),  -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()};
  std::vector<double> phases(dirs.size(), 0.0);
  for (int i = 0; i < opts.approach_samples; ++i) {
    Rng rng(seed, {stream::kGraspApproachDirection, uint64_t(i)});
    dirs.push_back(rng.UnitVector());
    phases.push_back(rng.Uniform(0, M_PI));
  }
  const Eigen::AlignedBox3d& bounds = eval.object().bounds;
  const Eigen::Vector3d centre = bounds.center();
  const double far = bounds.diagonal().norm() + 0.1;
  for (size_t i = 0; i < dirs.size(); ++i) {
    const Eigen::Vector3d z = dirs[i];
    const Eigen::Vector3d start = centre - far * z;
    const double t = eval.RayCast(start, z, 0, 2 * far);
    if (t < 0) continue;
    const Eigen::Vector3d s = start + t * z;
    const Eigen::Vector3d u = Perpendicular(z), v = z.cross(u);
    // Closing directions over half a turn: the other half gives the same grasps.
    for (int r = 0; r < opts.rotations; ++r) {
      const double phi = phases[i] + M_PI * r / opts.rotations;
      const Eigen::Vector3d y = std::cos(phi) * u + std::sin(phi) * v;
      for (double d : opts.approach_depths_m)
        samples->push_back({ToolFrame(s + d * z, z, y), i < 6 ? "axis" : "approach"});
    }
  }
}

/// Evaluates every sample; returns the grasps among them, best first, and counts the samples and
/// their failures in *result.
std::vector<GraspCandidate> EvaluateSamples(const GraspEvaluator& eval, const std::vector<Sample>& samples,
                                            int threads, const ProgressFn& progress, GraspPlanResult* result) {
  std::vector<GraspCandidate> evaluated(samples.size());
  std::atomic<size_t> done{0};
  const size_t total_work = samples.size();
  ParallelFor(samples.size(), threads, [&](size_t i) {
    evaluated[i] = eval.Evaluate(samples[i].T_obj_grasp);
    evaluated[i].found_by = samples[i].by;
    const size_t d = ++done;
    if (d % 256 == 0 || d == total_work) Report(progress, d, total_work, "grasp samples");
  });
  result->sampled = samples.size();
  result->candidates = samples.size();
  std::vector<GraspCandidate> pool;
  for (auto& c : evaluated) {
    if (!c.ok()) {
      ++result->failures[c.failure];
      continue;
    }
    ++result->valid_samples;
    if (c.quality.force_closure) ++result->force_closure_samples;
    pool.push_back(std::move(c));
  }
  std::stable_sort(pool.begin(), pool.end(), Better);
  return pool;
}

// ---------------------------------------------------------------------------------------------
// Suppression

/// Non-maximum suppression of `sorted` (best first) in SE(3): at most `limit` grasps no two of which
/// are within both nms thresholds (force-closure ones only when required). With axis_first, grasps
/// along the object's axes toward its centre come first, so that a nearby grasp with a marginally
/// higher epsilon does not replace them: they are the ones category rules look for (a box's top-down
/// grasp on its central axis).
std::vector<GraspCandidate> Suppress(const std::vector<GraspCandidate>& sorted, size_t limit, bool axis_first,
                                     const GraspPlanOptions& opts) {
  const double nms_t = opts.nms_translation_m, nms_r = opts.nms_rotation_deg * kDeg;
  std::vector<const GraspCandidate*> order;
  for (const auto& c : sorted)
    if (axis_first && c.found_by == "axis") order.push_back(&c);
  for (const auto& c : sorted)
    if (!axis_first || c.found_by != "axis") order.push_back(&c);
  std::vector<GraspCandidate> kept;
  for (const GraspCandidate* cp : order) {
    const GraspCandidate& c = *cp;
    if (opts.require_force_closure && !c.quality.force_closure) continue;
    bool dup = false;
    for (const auto& k : kept)
      if (GraspTranslationDistance(c.T_obj_grasp, k.T_obj_grasp) < nms_t &&
          GraspRotationDistance(c.T_obj_grasp, k.T_obj_grasp) < nms_r) {
        dup = true;
        break;
      }
    if (!dup) kept.push_back(c);
    if (kept.size() >= limit) break;
  }
  return kept;
}

// ---------------------------------------------------------------------------------------------
// 2. Annealing and polish

/// One simulated-annealing run (AnnealOptions) over pose offsets from `start`; returns the best grasp
/// seen (`start` itself when none is better), counting evaluations in *evals.
GraspCandidate Anneal(const GraspEvaluator& eval, const GraspCandidate& start, const AnnealOptions& an, Rng* rng,
                      size_t* evals) {
  const Eigen::Isometry3d T_obj_start = start.T_obj_grasp;
  double x[6] = {0, 0, 0, 0, 0, 0};
  GraspCandidate cur = start;
  GraspCandidate best = cur;
  const double scale[6] = {an.step_m, an.step_m, an.step_m, an.step_deg * kDeg, an.step_deg * kDeg,
                           an.step_deg * kDeg};
  for (int k = 1; k <= an.steps; ++k) {
    const double T = an.t0 * std::exp(-an.cooling * std::pow(double(k), 1.0 / 6.0));  // temperature
    double xn[6];
    for (int d = 0; d < 6; ++d) {
      const double u = rng->Uniform();
      const double y = (u < 0.5 ? -1.0 : 1.0) * T * (std::pow(1.0 + 1.0 / T, std::abs(2 * u - 1)) - 1.0);
      xn[d] = x[d] + scale[d] * y;
    }
    GraspCandidate c = eval.Evaluate(Perturb(T_obj_start, xn));
    ++*evals;
    const double de = cur.score() - c.score();  // energy = -score
    if (de <= 0 || rng->Uniform() < std::exp(-de / (T * an.accept_scale))) {
      std::copy(xn, xn + 6, x);
      cur = c;
    }
    if (c.ok() && c.score() > best.score()) {
      best = c;
      best.found_by = "anneal";
    }
  }
  return best;
}

/// NLopt's objective: the score of the pose offset by x from T_obj_grasp, keeping the best grasp.
struct PolishObjective {
  const GraspEvaluator* eval;
  Eigen::Isometry3d T_obj_grasp;
  GraspCandidate* best;
  size_t* evals;

  static double Score(unsigned, const double* x, double*, void* data) {
    auto* o = static_cast<PolishObjective*>(data);
    GraspCandidate g = o->eval->Evaluate(Perturb(o->T_obj_grasp, x));
    ++*o->evals;
    if (g.ok() && g.score() > o->best->score()) {
      *o->best = g;
      o->best->found_by = "polish";
    }
    return g.score();
  }
};

/// BOBYQA within +- polish_m / polish_deg of `start`; returns the best grasp seen (`start` when none
/// is better), counting evaluations in *evals.
GraspCandidate Polish(const GraspEvaluator& eval, const GraspCandidate& start, const AnnealOptions& an, size_t* evals) {
  nlopt::opt local(nlopt::LN_BOBYQA, 6);
  const double bt = an.polish_m, br = an.polish_deg * kDeg;
  local.set_lower_bounds({-bt, -bt, -bt, -br, -br, -br});
  local.set_upper_bounds({bt, bt, bt, br, br, br});
  local.set_initial_step({0.3 * bt, 0.3 * bt, 0.3 * bt, 0.3 * br, 0.3 * br, 0.3 * br});
  local.set_maxeval(an.polish_evaluations);
  GraspCandidate polished = start;
  PolishObjective objective{&eval, start.T_obj_grasp, &polished, evals};
  local.set_max_objective(&PolishObjective::Score, &objective);
  std::vector<double> xv(6, 0.0);
  double fx = 0;
  try {
    local.optimize(xv, fx);
  } catch (const std::exception&) {
    // NLopt stops by exception on round-off; the best pose seen so far is kept either way.
  }
  return polished;
}

/// Anneals (and polishes) from each start, start j drawing from its own generator; adds the results
/// to `pool` (re-sorted, best first) and their evaluations to result->candidates.
void AddRefined(const GraspEvaluator& eval, const std::vector<GraspCandidate>& starts, const AnnealOptions& an,
                uint64_t seed, int threads, std::vector<GraspCandidate>* pool, GraspPlanResult* result) {
  std::vector<GraspCandidate> refined(starts.size());
  std::vector<size_t> refine_evals(starts.size(), 0);
  ParallelFor(starts.size(), threads, [&](size_t j) {
    Rng rng(seed, {stream::kGraspAnnealRun, j});
    GraspCandidate best = Anneal(eval, starts[j], an, &rng, &refine_evals[j]);
    if (an.polish) best = Polish(eval, best, an, &refine_evals[j]);
    refined[j] = best;
  });
  for (size_t j = 0; j < refined.size(); ++j) {
    result->candidates += refine_evals[j];
    pool->push_back(refined[j]);
  }
  std::stable_sort(pool->begin(), pool->end(), Better);
}

// ---------------------------------------------------------------------------------------------
// 3. Robust epsilon

// The hull volume of the grasps a plan keeps: the search's candidates are evaluated without it.
void AddHullVolumes(const GraspEvaluator& eval, std::vector<GraspCandidate>* grasps) {
  for (GraspCandidate& g : *grasps)
    if (g.ok()) g.quality.volume = eval.Quality(g.contacts).volume;
}

/// Each grasp's robust epsilon: its mean epsilon over robust_samples pose perturbations (colliding
/// ones count 0), or its epsilon when there are none; then sorts by it (epsilon on ties).
void RankByRobustEpsilon(const GraspEvaluator& eval, const GraspPlanOptions& opts, uint64_t seed, int threads,
                         std::vector<GraspCandidate>* kept) {
  ParallelFor(kept->size(), threads, [&](size_t i) {
    GraspCandidate& g = (*kept)[i];
    if (opts.robust_samples == 0) {
      g.quality.robust_epsilon = g.quality.epsilon;
      return;
    }
    // The perturbations are keyed by the grasp's position in the sorted list, which does not depend
    // on the thread count.
    Rng rng(seed, {stream::kGraspRobustness, i});
    double sum = 0;
    for (int k = 0; k < opts.robust_samples; ++k) {
      double x[6];
      for (int d = 0; d < 3; ++d) x[d] = rng.Normal(0, opts.robust_sigma_m);
      for (int d = 3; d < 6; ++d) x[d] = rng.Normal(0, opts.robust_sigma_deg * kDeg);
      const GraspCandidate c = eval.Evaluate(Perturb(g.T_obj_grasp, x));
      sum += c.ok() ? c.quality.epsilon : 0.0;
    }
    g.quality.robust_epsilon = sum / opts.robust_samples;
  });
  std::stable_sort(kept->begin(), kept->end(), [](const GraspCandidate& a, const GraspCandidate& b) {
    if (a.quality.robust_epsilon != b.quality.robust_epsilon)
      return a.quality.robust_epsilon > b.quality.robust_epsilon;
    return a.quality.epsilon > b.quality.epsilon;
  });
}

/// Why a plan found no grasp: the object's size against the stroke and the pads, else the failures.
std::string WhyNoGrasp(const GraspPlanResult& result, const GripperModel& gripper, const GraspPlanOptions& opts,
                       double narrowest_m) {
  const double W = gripper.stroke_max_m;
  std::ostringstream why;
  const Eigen::Vector3d ext = result.object.bounds.sizes();
  why << "no grasp found among " << result.candidates << " candidates: ";
  if (!std::isfinite(narrowest_m) && ext.minCoeff() > W) {
    why << "the object is wider than the gripper's " << W * 1000 << " mm stroke everywhere (smallest extent "
        << ext.minCoeff() * 1000 << " mm)";
  } else if (ext.maxCoeff() < 2 * opts.min_width_m) {
    why << "the object is too small for the pads (largest extent " << ext.maxCoeff() * 1000 << " mm, minimum width "
        << opts.min_width_m * 1000 << " mm)";
  } else if (!std::isfinite(narrowest_m)) {
    why << "no two opposite surfaces lie within the " << W * 1000 << " mm stroke";
  } else {
    // A thin sheet somewhere (narrowest below min_width_m) says nothing of the rest of the surface:
    // the failures say why the candidates elsewhere were not grasps.
    if (narrowest_m < opts.min_width_m)
      why << "narrowest opposite surfaces " << narrowest_m * 1000 << " mm (minimum width " << opts.min_width_m * 1000
          << " mm); ";
    why << "every candidate failed (";
    bool first = true;
    for (const auto& [k, n] : result.failures) {
      why << (first ? "" : ", ") << k << " " << n;
      first = false;
    }
    why << "; " << result.valid_samples << " touched with both pads, " << result.force_closure_samples
        << " in force closure)";
  }
  return why.str();
}

/// options.target.samples tool poses in target's region, the tool point uniform in the ball. The first
/// half keep the target's own approach and closing axis: a thin wall between flat pads is a grasp only
/// with the pads square to it (a few degrees off and each pad touches with one edge, and the contacts'
/// line leaves the friction cones), which random directions almost never hit. The other half draw the
/// approach in the cone (uniform in solid angle) and the closing axis turned within the cone's angle
/// of the target's about it (any turn when the target gives none).
std::vector<Sample> TargetSamples(const GraspTarget& target, const TargetSeedOptions& ts, uint64_t seed, size_t k) {
  const Eigen::Vector3d a = target.approach_obj.normalized();
  const Eigen::Vector3d u = Perpendicular(a), v = a.cross(u);
  const double angle = target.angle_deg * kDeg;
  std::vector<Sample> samples;
  for (int i = 0; i < ts.samples; ++i) {
    Rng rng(seed, {stream::kGraspTargetSeeded, k, uint64_t(i)});
    const Eigen::Vector3d p = target.point_obj + target.radius_m * std::cbrt(rng.Uniform()) * rng.UnitVector();
    const bool square = 2 * i < ts.samples;
    const double cos_t = square ? 1.0 : rng.Uniform(std::cos(angle), 1.0), phi = rng.Uniform(0, 2 * M_PI);
    const double sin_t = std::sqrt(std::max(0.0, 1 - cos_t * cos_t));
    const Eigen::Vector3d z = cos_t * a + sin_t * (std::cos(phi) * u + std::sin(phi) * v);
    Eigen::Vector3d y0 = target.closing_obj ? Eigen::Vector3d(*target.closing_obj) : u;
    y0 = (y0 - y0.dot(z) * z);
    if (y0.norm() < 1e-9) y0 = Perpendicular(z);
    const double turn = target.closing_obj ? (square ? 0.0 : rng.Uniform(-angle, angle)) : rng.Uniform(0, M_PI);
    const Eigen::Vector3d y = Eigen::AngleAxisd(turn, z) * y0.normalized();
    samples.push_back({ToolFrame(p, z, y), "target"});
  }
  return samples;
}

// Both planners refuse options or a gripper that are out of range before building anything.
void CheckPlanInputs(const GraspPlanOptions& opts, const GripperModel& gripper) {
  if (auto why = opts.Check(); !why.empty()) throw UsageError(why);
  if (auto why = gripper.Check(); !why.empty()) throw UsageError("gripper: " + why);
}

}  // namespace

GraspPlanResult PlanGraspsNearTargets(const TriMesh& mesh, const GripperModel& gripper, const GraspPlanOptions& opts,
                                      const std::vector<GraspTarget>& targets, uint64_t seed, int threads) {
  CheckPlanInputs(opts, gripper);
  const auto t_start = std::chrono::steady_clock::now();
  GraspEvaluator eval(mesh, gripper, opts);
  GraspPlanResult result;
  result.object = eval.object();
  for (size_t k = 0; k < targets.size(); ++k) {
    const GraspTarget& target = targets[k];
    auto in_region = [&](const GraspCandidate& c) { return MeasureTargetMiss(target, c.T_obj_grasp).in_region; };
    auto keep_in_region = [&](std::vector<GraspCandidate>* pool) {
      pool->erase(std::remove_if(pool->begin(), pool->end(), [&](const GraspCandidate& c) { return !in_region(c); }),
                  pool->end());
    };
    // Target k's annealing and robustness draw from streams of their own, not PlanGrasps'.
    const uint64_t target_seed = Rng(seed, {stream::kGraspTargetSeeded, k}).Next();
    GraspPlanResult counts;
    std::vector<GraspCandidate> pool = EvaluateSamples(eval, TargetSamples(target, opts.target, seed, k), threads, {}, &counts);
    keep_in_region(&pool);
    AddRefined(eval, Suppress(pool, size_t(opts.target.anneal_starts), false, opts), opts.anneal, target_seed, threads,
               &pool, &counts);
    keep_in_region(&pool);
    std::vector<GraspCandidate> kept = Suppress(pool, size_t(opts.target.count), false, opts);
    RankByRobustEpsilon(eval, opts, target_seed, threads, &kept);
    AddHullVolumes(eval, &kept);
    counts.candidates += kept.size() * size_t(opts.robust_samples);
    result.candidates += counts.candidates;
    result.sampled += counts.sampled;
    result.valid_samples += counts.valid_samples;
    result.force_closure_samples += counts.force_closure_samples;
    for (const auto& [why, n] : counts.failures) result.failures[why] += n;
    for (GraspCandidate& g : kept) {
      if (g.found_by != "target") g.found_by = "target+" + g.found_by;
      result.grasps.push_back(std::move(g));
    }
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return result;
}

GraspRecord ToGraspRecord(const GraspCandidate& g) {
  GraspRecord r;
  r.T_obj_grasp = g.T_obj_grasp;
  r.width_m = g.width_m;
  nlohmann::json q;
  q["force_closure"] = g.quality.force_closure;
  q["epsilon"] = g.quality.epsilon;
  q["volume"] = g.quality.volume;
  q["robust_epsilon"] = g.quality.robust_epsilon;
  q["wrench_rank"] = g.quality.wrench_rank;
  r.extra["quality"] = q;
  nlohmann::json cs = nlohmann::json::array();
  for (const auto& c : g.contacts)
    cs.push_back({{"side", c.side},
                  {"point", {c.point.x(), c.point.y(), c.point.z()}},
                  {"normal", {c.normal.x(), c.normal.y(), c.normal.z()}}});
  r.extra["contacts"] = cs;
  r.extra["found_by"] = g.found_by;
  return r;
}

GraspFile ToGraspFile(const GraspPlanResult& plan, const std::string& gripper, const std::string& object) {
  GraspFile f;
  f.gripper = gripper;
  f.object = object;
  for (const auto& g : plan.grasps) f.grasps.push_back(ToGraspRecord(g));
  const auto& o = plan.object;
  auto v3 = [](const Eigen::Vector3d& v) { return nlohmann::json{v.x(), v.y(), v.z()}; };
  f.extra["object_info"] = {{"bounds_min", v3(o.bounds.min())}, {"bounds_max", v3(o.bounds.max())},
                            {"center", v3(o.center)},           {"center_is_mass", o.closed_mass},
                            {"radius_m", o.radius_m},           {"table_z", o.table_z}};
  nlohmann::json failures = nlohmann::json::object();
  for (const auto& [k, n] : plan.failures) failures[k] = n;
  f.extra["stats"] = {{"candidates", plan.candidates},
                      {"sampled", plan.sampled},
                      {"valid_samples", plan.valid_samples},
                      {"force_closure_samples", plan.force_closure_samples},
                      {"sample_failures", failures}};
  return f;
}

GraspPlanResult PlanGrasps(const TriMesh& mesh, const GripperModel& gripper, const GraspPlanOptions& opts,
                           uint64_t seed, int threads, const ProgressFn& progress) {
  CheckPlanInputs(opts, gripper);
  const auto t_start = std::chrono::steady_clock::now();
  GraspEvaluator eval(mesh, gripper, opts);
  GraspPlanResult result;
  result.object = eval.object();
  const SurfaceSampler sampler(mesh);
  if (!(sampler.area() > 0)) throw ValueError("the mesh has no area");

  double narrowest_m = 0;
  std::vector<Sample> samples =
      AntipodalSamples(FindAntipodalPairs(eval, sampler, gripper, opts, seed, threads, &narrowest_m), opts);
  AddApproachSamples(eval, opts, seed, &samples);
  std::vector<GraspCandidate> pool = EvaluateSamples(eval, samples, threads, progress, &result);
  AddRefined(eval, Suppress(pool, size_t(opts.anneal.starts), false, opts), opts.anneal, seed, threads, &pool,
             &result);
  std::vector<GraspCandidate> kept = Suppress(pool, size_t(opts.count), true, opts);
  RankByRobustEpsilon(eval, opts, seed, threads, &kept);
  AddHullVolumes(eval, &kept);
  result.candidates += kept.size() * size_t(opts.robust_samples);
  result.grasps = std::move(kept);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  if (result.grasps.empty()) throw WorkError(WhyNoGrasp(result, gripper, opts, narrowest_m));
  return result;
}

}  // namespace gf
