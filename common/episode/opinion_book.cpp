#include "episode/opinion_book.hpp"

namespace og {

OpinionBook::OpinionBook(const Scenario& s, int self)
    : s_(s), layout_(option_layout(s)), self_(self), received_(s.num_vehicles()),
      forfeited_(s.num_vehicles()) {}

void OpinionBook::start() {
  o_ = initial_opinion_state(s_);
  z_pred_ = o_.z;
  lambda_pred_ = o_.lambda;
}

bool OpinionBook::resume(int k, const std::vector<std::optional<OpinionSample>>& recorded,
                         const std::optional<OpinionSample>& own_last) {
  const OpinionState init = initial_opinion_state(s_);
  Eigen::VectorXd z = started() ? o_.z : init.z;
  Eigen::VectorXd lambda = started() ? o_.lambda : init.lambda;
  bool used_own = false;
  for (int j = 0; j < s_.num_vehicles(); ++j) {
    const int mj = layout_.num_options(j);
    const bool own = j == self_ && own_last && own_last->z.size() == mj;
    const std::optional<OpinionSample>& src =
        own ? own_last : (j < static_cast<int>(recorded.size()) ? recorded[j] : std::nullopt);
    if (!src || src->z.size() != mj || !src->z.allFinite() || !std::isfinite(src->lambda)) {
      continue;
    }
    z.segment(layout_.offset(j), mj) = src->z;
    lambda(j) = src->lambda;
    used_own = used_own || own;
  }
  o_.z = z;
  o_.zbar = z;
  o_.lambda = lambda;
  drop_before(k);
  z_pred_ = o_.z;
  lambda_pred_ = o_.lambda;
  return used_own;
}

void OpinionBook::receive(int v, int step, const Eigen::VectorXd& z, double lambda) {
  if (forfeited_[v].count(step)) return;
  received_[v][step] = Sample{z, lambda};
}

void OpinionBook::forfeit(int v, int step) {
  if (!has(v, step)) forfeited_[v].insert(step);
}

void OpinionBook::drop_before(int k) {
  for (auto& r : received_) r.erase(r.begin(), r.lower_bound(k));
  for (auto& f : forfeited_) f.erase(f.begin(), f.lower_bound(k));
}

bool OpinionBook::has(int v, int step) const { return received_[v].count(step) > 0; }

void OpinionBook::advance(int k, bool exact_only) {
  Eigen::VectorXd z = z_pred_, lambda = lambda_pred_;
  for (int j = 0; j < s_.num_vehicles(); ++j) {
    if (j == self_ || received_[j].empty()) continue;
    auto it = received_[j].find(k);
    if (it == received_[j].end()) {
      if (exact_only) continue;
      it = received_[j].upper_bound(k);  // real time: the newest not newer than k
      if (it == received_[j].begin()) continue;
      --it;
    }
    z.segment(layout_.offset(j), layout_.num_options(j)) = it->second.z;
    lambda(j) = it->second.lambda;
  }
  o_.zbar = o_.z;
  o_.z = z;
  o_.lambda = lambda;
  drop_before(k);
  z_pred_ = o_.z;
  lambda_pred_ = o_.lambda;
}

void OpinionBook::predicted(int v, const OpinionUpdate& u) {
  z_pred_.segment(layout_.offset(v), layout_.num_options(v)) = u.z_next;
  lambda_pred_(v) = u.lambda_next;
}

void OpinionBook::clear() {
  for (auto& r : received_) r.clear();
  for (auto& f : forfeited_) f.clear();
  o_ = OpinionState{};
  z_pred_.resize(0);
  lambda_pred_.resize(0);
}

}  // namespace og
