// ehlc topics: what is on a DDS domain, as any DDS tool sees it (the built-in topics).
#include <iomanip>
#include <iostream>
#include <memory>

#include "commands.h"
#include "ehlc/io/dds/topics.h"

namespace ehlc::cli {
namespace {

struct TopicsOptions {
  int domain = 0;
  int listen_ms = 2000;
};

std::string qos_text(const io::dds::TopicInfo& t) {
  std::string q = t.reliable ? "reliable" : "best-effort";
  q += t.transient_local ? ", transient-local" : ", volatile";
  q += t.depth < 0 ? ", keep-all" : ", keep-last " + std::to_string(t.depth);
  return q;
}

int run_topics(const TopicsOptions& o) {
  const io::dds::DomainSnapshot s =
      io::dds::discover(static_cast<dds_domainid_t>(o.domain), std::chrono::milliseconds(o.listen_ms));
  std::cout << "domain " << o.domain << ": " << s.participants << " other participant"
            << (s.participants == 1 ? "" : "s") << ", " << s.topics.size() << " topics\n";
  for (const io::dds::TopicInfo& t : s.topics) {
    std::cout << "  " << std::left << std::setw(24) << t.name << " " << std::setw(28) << t.type << std::right << " "
              << t.writers << " writer" << (t.writers == 1 ? "" : "s") << ", " << t.readers << " reader"
              << (t.readers == 1 ? "" : "s") << "  (" << qos_text(t) << ")\n";
  }
  return 0;
}

}  // namespace

Command add_topics_command(CLI::App& app) {
  auto o = std::make_shared<TopicsOptions>();
  CLI::App* c = app.add_subcommand("topics", "List the topics, types, writers, readers and QoS on a DDS domain");
  c->add_option("--domain", o->domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  c->add_option("--listen-ms", o->listen_ms, "how long to listen to discovery")
      ->check(CLI::Range(1, 600000))
      ->capture_default_str();
  return {c, [o] { return run_topics(*o); }};
}

}  // namespace ehlc::cli
