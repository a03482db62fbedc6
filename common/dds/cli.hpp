// The command-line options every DDS process shares (world, agents, tools),
// each string bounded at parse (util/cli_bounds.hpp).
#pragma once

#include <CLI/CLI.hpp>

#include "dds/participant.hpp"
#include "util/cli_bounds.hpp"

namespace og::dds {

inline void add_dds_options(CLI::App& app, DdsOptions& o) {
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--profiles", o.profiles_file,
                 "Fast DDS XML profiles file (deploy/dds/profiles.xml: QoS and participants)")
      ->check(cli::path())
      ->check(CLI::ExistingFile);
  app.add_option("--participant-profile", o.participant_profile,
                 "participant profile of --profiles to use (default: this host only)")
      ->check(cli::text(255));
  app.add_option("--discovery-server", o.discovery_server,
                 "IP:PORT of a `fastdds discovery` server: join it as a client")
      ->check(cli::text(255));
  app.add_option("--peers", o.peers, "comma-separated IPs of unicast discovery peers")
      ->check(cli::text());
  app.add_flag("--lan", o.lan, "discover peers by multicast on every interface");
  app.add_option("--secure", o.secure_dir,
                 "directory with DDS Security material (deploy/security/make_security.sh)")
      ->check(cli::path())
      ->check(CLI::ExistingDirectory);
  app.add_option("--identity", o.identity, "identity name in --secure (default: the role)")
      ->check(cli::identifier(kMaxIdChars));
}

}  // namespace og::dds
