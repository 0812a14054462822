// How exposed the DDS domains are (dds/exposure.h).
#include "ehlc/io/dds/exposure.h"

#include <dds/ddsrt/xmlparser.h>

#include <strings.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>

#include "ehlc/io/dds/security.h"

namespace ehlc::io::dds {
namespace {

bool same(const char* a, const char* b) noexcept { return strcasecmp(a, b) == 0; }

// What one configuration document names: its elements, by the parser's element info (index + 1),
// each with whether it lies in a <Domain> of another id than this process's (ignored).
struct Scan {
  struct Element {
    std::string name;
    bool ignored = false;
  };
  std::vector<Element> open;
  Exposure* into = nullptr;
  int domain = -1;
  std::string error;

  [[nodiscard]] bool ignored(uintptr_t elem) const { return elem != 0 && open[elem - 1].ignored; }
  [[nodiscard]] bool is(uintptr_t elem, const char* name) const {
    return elem != 0 && !open[elem - 1].ignored && same(open[elem - 1].name.c_str(), name);
  }

  static int on_open(void* varg, uintptr_t parent, uintptr_t* elem, const char* name, int /*line*/) {
    auto* s = static_cast<Scan*>(varg);
    s->open.push_back({name, s->ignored(parent)});
    *elem = s->open.size();
    if (s->is(*elem, "Security")) s->into->secured = true;
    return 0;
  }
  static int on_attr(void* varg, uintptr_t elem, const char* name, const char* value, int /*line*/) {
    auto* s = static_cast<Scan*>(varg);
    if (s->is(elem, "Domain") && same(name, "Id") && !same(value, "any") &&
        (s->domain < 0 || std::string(value) != std::to_string(s->domain))) {
      s->open[elem - 1].ignored = true;  // another domain's section (its children inherit it)
      return 0;
    }
    if (!s->is(elem, "NetworkInterface")) return 0;
    if (same(name, "name") || same(name, "address")) s->into->interfaces.emplace_back(value);
    if (same(name, "autodetermine") && same(value, "true")) s->into->interfaces.emplace_back("autodetermine");
    return 0;
  }
  static int on_data(void* varg, uintptr_t elem, const char* data, int /*line*/) {
    auto* s = static_cast<Scan*>(varg);
    if (s->is(elem, "NetworkInterfaceAddress")) s->into->interfaces.emplace_back(data);
    return 0;
  }
  static int on_close(void* /*varg*/, uintptr_t /*elem*/, int /*line*/) { return 0; }
  static void on_error(void* varg, const char* msg, int line) {
    static_cast<Scan*>(varg)->error = std::string(msg) + " (line " + std::to_string(line) + ")";
  }
};

// Parses one XML document or fragment from `text` at `at`; returns where it ended.
std::size_t scan_xml(const std::string& text, std::size_t at, Exposure& e, int domain, const std::string& what,
                     bool whole) {
  Scan scan;
  scan.into = &e;
  scan.domain = domain;
  const ddsrt_xmlp_callbacks cb{Scan::on_open, Scan::on_attr, Scan::on_data, Scan::on_close, Scan::on_error};
  const std::unique_ptr<ddsrt_xmlp_state, void (*)(ddsrt_xmlp_state*)> st(
      ddsrt_xmlp_new_string(text.c_str() + at, &scan, &cb), ddsrt_xmlp_free);
  // A fragment of the list, as Cyclone reads one: the list goes on after it, `</>` closes an
  // element, and a missing close tag ends it.
  if (!whole) ddsrt_xmlp_set_options(st.get(), DDSRT_XMLP_ANONYMOUS_CLOSE_TAG | DDSRT_XMLP_MISSING_CLOSE_AS_EOF);
  if (ddsrt_xmlp_parse(st.get()) < 0) {
    e.unreadable = what + ": " + (scan.error.empty() ? "not XML" : scan.error);
    return text.size();
  }
  return at + ddsrt_xmlp_get_bufpos(st.get());
}

bool is_loopback(const std::string& name) {
  return name == "lo" || name == "lo0" || name == "localhost" || name == "::1" || name.rfind("127.", 0) == 0;
}

}  // namespace

Exposure exposure_of(const std::string& uri, bool security_from_environment, int domain) {
  Exposure e;
  e.secured = security_from_environment;
  if (uri.empty()) {
    e.source = "the compiled-in loopback configuration";
    e.loopback = true;
    e.interfaces = {"127.0.0.1"};
    return e;
  }
  e.source = "CYCLONEDDS_URI";
  std::size_t i = 0;
  while (i < uri.size() && e.unreadable.empty()) {
    const char c = uri[i];
    if (c == ',' || c == ' ' || c == '\t' || c == '\n' || c == '\r') {
      ++i;
      continue;
    }
    if (c == '<') {
      i = scan_xml(uri, i, e, domain, "CYCLONEDDS_URI's XML", false);
      continue;
    }
    const std::size_t end = std::min(uri.find(',', i), uri.size());
    std::string path = uri.substr(i, end - i);
    i = end;
    if (path.rfind("file://", 0) == 0) path.erase(0, 7);
    std::ifstream in(path);
    std::ostringstream text;
    text << in.rdbuf();
    if (!in) {
      e.unreadable = path + ": cannot be read";
      break;
    }
    (void)scan_xml(text.str(), 0, e, domain, path, true);
  }
  e.loopback = e.unreadable.empty() && !e.interfaces.empty();
  for (const std::string& name : e.interfaces) e.loopback = e.loopback && is_loopback(name);
  return e;
}

Exposure exposure_from_environment(int domain) {
  // NOLINTNEXTLINE(concurrency-mt-unsafe): getenv races only with setenv, which ehlc never calls
  const char* uri = std::getenv("CYCLONEDDS_URI");
  return exposure_of(uri != nullptr ? uri : "", security_from_environment().has_value(), domain);
}

std::string exposure_warning(const Exposure& e) {
  if (e.secured || e.loopback) return {};
  std::string where;
  if (!e.unreadable.empty()) {
    where = "its configuration could not be read (" + e.unreadable + ")";
  } else if (e.interfaces.empty()) {
    where = e.source + " names no interface, so Cyclone picks one, not loopback if it can";
  } else {
    for (const std::string& name : e.interfaces) where += (where.empty() ? "" : ", ") + name;
    where = e.source + " names the interface " + where;
  }
  return "DDS Security is off and the domain is not confined to loopback (" + where +
         "): anyone who reaches that network can write this axis's states, commands, setpoints and enable "
         "requests. Secure it (EHLC_DDS_SECURITY=DIR, docs/security.md) or keep it on loopback (unset "
         "CYCLONEDDS_URI, or io/dds/loopback.xml)";
}

}  // namespace ehlc::io::dds
