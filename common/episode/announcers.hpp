// Who speaks for a vehicle, as an agent sees it, without any transport.
//
// The world is the authority: its state names, per vehicle, the owner's
// agent id and the participant that announced it (the owner's writer, as
// the world's transport saw it). An agent takes another vehicle's opinion
// only when it came in that vehicle's partition from a writer of that
// participant: identity from the transport, never from the agent_id a
// payload carries. (Taking the first announcer of an id instead would let a
// forger that announces faster than the owner's samples travel win.)
//
// This book maps the announcement writers and instances an agent sees to
// (agent id, participant), so that when one loses its liveliness the agent
// knows whether it was a vehicle's owner (then it models that vehicle's
// opinion) or someone else using the id (then nothing changes). It holds at
// most `capacity` announcers: a flood of made-up ids cannot grow it.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "episode/messages.hpp"

namespace og {

// Whether a sample that came in vehicle `from`'s partition (0-based) from
// `writer` speaks for vehicle v, whose owner the world says announced from
// participant `owner_participant`.
inline bool speaks_for(int v, const EndpointKey& owner_participant, int from,
                       const EndpointKey& writer) {
  return v == from && owner_participant != EndpointKey{} &&
         same_participant(owner_participant, writer);
}

class Announcers {
 public:
  struct Announcer {
    std::string id;
    int vehicle = -1;  // whose partition it announced in
    EndpointKey instance{};
    EndpointKey writer{};
  };

  explicit Announcers(std::size_t capacity) : capacity_(capacity) {}

  // An announcement of `id` in vehicle v's partition. Returns why it was not
  // kept (the book is full), or nothing.
  std::optional<std::string> announced(const std::string& id, int v, const EndpointKey& instance,
                                       const EndpointKey& writer) {
    for (auto& a : live_) {
      if (a.id == id && same_participant(a.writer, writer)) {
        a = Announcer{id, v, instance, writer};
        return std::nullopt;
      }
    }
    if (live_.size() >= capacity_) {
      return "announcement of '" + id + "' in vehicle " + std::to_string(v + 1) +
             "'s partition: already " + std::to_string(capacity_) + " announcers known";
    }
    live_.push_back(Announcer{id, v, instance, writer});
    return std::nullopt;
  }

  // The announcers gone with a lost writer (by_writer) or a not-alive
  // instance. They leave the book, but the last `capacity` of them are
  // remembered: a paused process that resumes comes back by its writer.
  std::vector<Announcer> lost(const EndpointKey& key, bool by_writer) {
    std::vector<Announcer> out;
    move_if(live_, gone_, out,
            [&](const Announcer& a) { return (by_writer ? a.writer : a.instance) == key; });
    while (gone_.size() > capacity_) gone_.erase(gone_.begin());
    return out;
  }

  // The announcers whose writer's liveliness returned; they are back in the book.
  std::vector<Announcer> regained(const EndpointKey& writer) {
    std::vector<Announcer> out;
    move_if(gone_, live_, out, [&](const Announcer& a) { return a.writer == writer; });
    return out;
  }

  std::size_t size() const { return live_.size(); }

 private:
  template <class Pred>
  static void move_if(std::vector<Announcer>& from, std::vector<Announcer>& to,
                      std::vector<Announcer>& moved, Pred pred) {
    for (std::size_t i = 0; i < from.size();) {
      if (pred(from[i])) {
        moved.push_back(from[i]);
        to.push_back(from[i]);
        from.erase(from.begin() + static_cast<std::ptrdiff_t>(i));
      } else {
        ++i;
      }
    }
  }

  std::size_t capacity_;
  std::vector<Announcer> live_;
  std::vector<Announcer> gone_;  // lost, remembered for a return (bounded)
};

}  // namespace og
