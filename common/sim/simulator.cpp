#include "sim/simulator.hpp"

#include <chrono>
#include <cstdio>

namespace og {

Simulator::Simulator(const Scenario& s) : s_(s), planner_(s) {}

EpisodeResult Simulator::run(const std::function<void(const StepRecord&)>& on_step) {
  EpisodeResult res;
  const int n = s_.num_vehicles();
  const OptionLayout& lay = planner_.layout();
  JointState x(kNx * n);
  for (int i = 0; i < n; ++i) x.segment<kNx>(kNx * i) = s_.vehicles[i].x0;
  OpinionState o;
  o.z = initial_opinions(s_);
  o.zbar = o.z;  // z_{-1} = z_0
  o.lambda = Eigen::VectorXd::Constant(n, s_.ginod.lambda0);

  for (int k = 0; k < s_.steps; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    planner_.prepare(x, o);
    StepRecord row;
    row.step = k;
    row.t = k * s_.dt;
    JointControl u(kNu * n);
    Eigen::VectorXd z_next(lay.total()), lambda_next(n);
    for (int i = 0; i < n; ++i) {
      const PlanResult p = planner_.control(i, s_.vehicles[i].policy);
      if (p.fallback) ++res.fallbacks;
      u.segment<kNu>(kNu * i) = p.u;
      const OpinionUpdate up = planner_.opinion(i);
      z_next.segment(lay.offset(i), lay.num_options(i)) = up.z_next;
      lambda_next(i) = up.lambda_next;
      row.poi.push_back(up.poi);
    }
    row.plan_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    for (int i = 0; i < n; ++i) {
      row.x.push_back(x.segment<kNx>(kNx * i));
      row.u.push_back(u.segment<kNu>(kNu * i));
      row.z.push_back(o.z.segment(lay.offset(i), lay.num_options(i)));
      row.lambda.push_back(o.lambda(i));
    }
    if (on_step) on_step(row);
    res.record.steps.push_back(std::move(row));
    o.zbar = o.z;
    o.z = z_next;
    o.lambda = lambda_next;
    x = joint_step(s_.vehicle, x, u, s_.dt);
  }
  for (int i = 0; i < n; ++i) res.record.final_state.push_back(x.segment<kNx>(kNx * i));
  res.summary = summarize(s_, res.record);
  res.summary.extra_counters.emplace_back("fallbacks", res.fallbacks);
  return res;
}

std::string progress_line(const Scenario& s, const StepRecord& r) {
  std::string line;
  char buf[160];
  std::snprintf(buf, sizeof buf, "step %3d/%d t=%5.1fs", r.step + 1, s.steps, r.t);
  line += buf;
  for (std::size_t i = 0; i < r.x.size(); ++i) {
    const Eigen::VectorXd p = softmax(r.z[i]);
    std::snprintf(buf, sizeof buf, " | car%zu x=%5.1f y=%5.2f v=%4.2f P=", i + 1, r.x[i](PX),
                  r.x[i](PY), r.x[i](V));
    line += buf;
    for (int l = 0; l < p.size(); ++l) {
      std::snprintf(buf, sizeof buf, "%s%.2f", l ? "/" : "", p(l));
      line += buf;
    }
    std::snprintf(buf, sizeof buf, " lam=%.2f PoI=%.2f", r.lambda[i], r.poi[i]);
    line += buf;
  }
  std::snprintf(buf, sizeof buf, " | %.1f ms", r.plan_ms);
  return line + buf;
}

}  // namespace og
