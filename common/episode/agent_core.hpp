// A GiNOD agent's protocol, without any transport: the counterpart of the
// world's referee (world/referee.hpp). It takes the samples an agent hears
// as plain values (episode/messages.hpp) with the endpoint keys the transport
// saw, reads time from a clock it is given, and hands back what to publish
// (opinions, subgame solutions, the control) and until when it waits. The
// DDS adaptor (agents/ginod_agent.cpp) only moves samples in and out.
//
// One step k, as the adaptor drives it:
//   1. on_state(x_k): follows one world, checks the scenario digest, answers
//      a waiting world with the initial opinion, ends with the episode;
//      returns Plan when step k is to be planned;
//   2. the adaptor feeds the announcements it holds, then begin_step():
//      the opinion book is started or resumed, this agent's share of the
//      subgames is solved and goes out at once (shared solving,
//      episode/shared_solving.hpp), and the step's deadlines are set;
//   3. the adaptor feeds opinions, solutions and announcements as they come
//      until step_ready() or the clock reaches wake_by();
//   4. finish_step(): the subgames still missing are taken over (a late or
//      dead agent's share), the opinions advance (the missing ones from this
//      agent's model), the planner chooses the control, and the agent's own
//      opinion for k + 1 (and the model of every vehicle nobody speaks for)
//      and the control go out.
//
// The deadlines. Lockstep: the others' opinions are waited for up to the
// opinion timeout, their solutions for as long again as this agent's own
// share took (at least kMinShareWait). Real time: the solutions up to the
// share wait after the state (by default 40% of the measured state period),
// and in both at least a quarter longer than the own share took. A sharer
// known to be gone is not waited for. Whatever is missing then is solved here.
#pragma once

#include <array>
#include <chrono>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "episode/announcers.hpp"
#include "episode/messages.hpp"
#include "episode/opinion_book.hpp"
#include "episode/shared_solving.hpp"
#include "planning/agent_planner.hpp"
#include "util/log_limit.hpp"
#include "util/period_estimate.hpp"

namespace og {

using AgentClock = std::chrono::steady_clock;

// Lockstep: the least time an agent waits for the others' subgame solutions
// once its own share is solved.
inline constexpr std::chrono::milliseconds kMinShareWait{50};

struct AgentOptions {
  int vehicle = 0;  // 0-based
  Policy policy = Policy::L0;
  std::string agent_id;
  double opinion_timeout_s = 10.0;  // lockstep: wait this long for the others' opinions
  double world_timeout_s = 5.0;     // the world gone this long: exit (the adaptor's)
  bool stay = false;                // after an episode, wait for the world's next one
  // Shared subgame solving: take a share of every step's subgames, publish
  // their solutions and use the others'.
  bool share_subgames = true;
  // Real time: how long after a state this agent waits for the others'
  // solutions before it solves the missing ones itself; 0: 40% of the
  // measured state period (and never less than 1.25 times its own share).
  double share_wait_ms = 0.0;
};

// A log line for the adaptor to write (the core has no logger).
struct AgentNote {
  enum class Level { Info, Warn, Error };
  Level level = Level::Info;
  std::string text;
};

// What the agent has to send, in this order: solutions, opinions, control.
struct AgentOutbox {
  std::vector<SolutionMsg> solutions;
  std::vector<OpinionMsg> opinions;
  std::optional<ControlMsg> control;
  std::vector<AgentNote> notes;
};

// Who publishes a vehicle's opinion, as the world's state says.
enum class OpinionSource {
  Unknown,   // no state seen yet
  OwnAgent,  // its own agent (registered, alive, publishes): waited for in lockstep
  Modelled,  // nobody: this agent models it and publishes the model
};

struct SharingCounts {
  long long solved = 0;      // subgames of this agent's shares
  long long received = 0;    // solutions taken from the others
  long long taken_over = 0;  // subgames of others' shares solved here (late or gone)
  long long alone = 0;       // steps with nobody to share with
  // own opinions of other vehicles' agents that failed the value checks
  // (each the vehicle's opinion missing for its step: OpinionBook::forfeit)
  long long invalid_opinions = 0;
};

class AgentCore {
 public:
  using Now = std::function<AgentClock::time_point()>;

  AgentCore(const Scenario& s, const AgentOptions& o, Now now = &AgentClock::now);

  // What the adaptor does after a state.
  enum class Action {
    Ignore,  // nothing to plan (waiting, finished with --stay, old, another world)
    Plan,    // step k is to be planned: feed the announcements, then begin_step()
    Exit,    // stop with exit_code
  };
  struct Verdict {
    Action action = Action::Ignore;
    int exit_code = 0;  // with Exit: 0 finished, 2 another scenario, 4 aborted
  };
  Verdict on_state(const StateMsg& st);

  // Step k (after on_state returned Plan). Throws nothing: a state this
  // agent cannot plan from is noted and the step closed.
  void begin_step();
  bool step_open() const { return open_; }
  // The step's latest end: finish_step() is due then, whatever is missing.
  AgentClock::time_point wake_by() const { return deadline_; }
  // Everything the step waits for is in (or its deadline passed).
  bool step_ready() const;
  // Whether solutions are waited for this step (the adaptor need not read them otherwise).
  bool wants_solutions() const { return open_ && !share_.empty(); }
  void finish_step();

  // Samples. from: the vehicle (0-based) whose partition the sample came in;
  // instance, writer: the transport's keys of its instance and writer.
  void on_announcement(const std::string& agent_id, int from, const EndpointKey& instance,
                       const EndpointKey& writer);
  // An announcement instance lost its writers.
  void on_announcement_gone(const EndpointKey& instance);
  // An announcement writer's liveliness lost or regained.
  void on_liveliness(const EndpointKey& writer, bool alive);
  void on_opinion(const OpinionMsg& m, int from, const EndpointKey& writer);
  void on_solution(const SolutionMsg& m, int from, const EndpointKey& writer);
  // A sample the adaptor refused before it could be converted (e.g. another IDL version).
  enum class Rejected { Announcement, Opinion, Solution, State };
  void reject(Rejected kind, const std::string& why);

  AgentOutbox take_outbox();

  const Scenario& scenario() const { return s_; }
  const AgentOptions& options() const { return opt_; }
  const std::string& digest() const { return digest_; }
  // The world followed ("" until the first state): the adaptor answers its states first.
  const std::string& world_id() const { return world_id_; }
  // Why this game's subgames are not shared ("" if they are).
  const std::string& no_sharing() const { return no_sharing_; }
  int last_step() const { return last_step_; }
  long long rejected() const { return rejected_; }
  const SharingCounts& counts() const { return counts_; }
  OpinionSource source(int v) const { return source_[v]; }
  const OpinionBook& book() const { return book_; }
  // The subgames shared with the other agents (0 where they are not shared).
  int shared_subgames() const { return no_sharing_.empty() ? layout_.num_combos() : 0; }

 private:
  void note(AgentNote::Level level, std::string text);
  void update_registry(const StateMsg& st);
  void mark_gone(const std::vector<Announcers::Announcer>& lost);
  void set_dead(const std::string& id);
  void publish_opinion(int vehicle, int step, const OpinionUpdate& u, bool modelled);
  void publish_solution(int c, int step);
  std::vector<int> sharers() const;
  bool solutions_in() const;
  bool opinions_in() const;
  bool own_group_only() const { return opt_.share_subgames && !s_.solver.warm_start; }
  void begin_step_unchecked();
  void finish_step_unchecked();
  void note_sharing();

  Scenario s_;
  AgentOptions opt_;
  Now now_;
  std::string digest_;
  AgentPlanner planner_;
  OptionLayout layout_;
  OpinionBook book_;
  Announcers announcers_;  // who announced which id (for liveliness)
  AgentOutbox out_;

  std::string world_id_;
  unsigned long long episode_ = 0;
  unsigned long long finished_ = 0;  // last episode seen finished (with stay)
  int last_step_ = -1;
  int planning_step_ = 0;  // the step being planned (opinions for it and the next are kept)

  // the registry, from the world's state
  std::vector<OpinionSource> source_;
  std::vector<std::string> owner_;
  std::vector<EndpointKey> owner_participant_;
  std::vector<bool> solves_;    // its agent takes a share (the world's state)
  std::set<std::string> dead_;  // agents whose liveliness was lost

  // the step
  StateMsg state_;  // the state being answered
  bool open_ = false;
  bool continuing_ = false;
  bool wait_opinions_ = false;
  JointState x_;
  std::vector<int> share_;  // this step's sharers (empty: solving alone)
  double compute_ms_ = 0.0;
  AgentClock::time_point state_time_{}, solutions_by_{}, deadline_{};
  PeriodEstimate period_;

  std::string no_sharing_;
  struct Early {
    long long step = -1;  // the step it is for (-1: none)
    SubgameSolution solution;
  };
  std::vector<Early> early_;  // per subgame: solutions for the next step

  long long rejected_ = 0;
  std::array<LogLimit, 4> log_limits_;  // per Rejected kind
  LogLimit takeover_log_;
  SharingCounts counts_;
};

}  // namespace og
