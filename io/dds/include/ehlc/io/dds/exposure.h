// How exposed this process's DDS domains are: secured or not (DDS Security), confined to the
// loopback interface or not. A node that runs unsecured on another interface says so at its start,
// on stdout and as an EVENT_WARNING, with the fix: anyone on that network could write its axis's
// states, commands, setpoints and requests (docs/security.md, "Threats").
//
// Read from the configuration as Cyclone reads it: CYCLONEDDS_URI unset or empty is the compiled-in
// loopback configuration (io/dds/loopback.xml); otherwise its items, comma-separated XML fragments
// and file URIs, are parsed with Cyclone's own XML parser (ddsrt_xmlp) for the interfaces they
// name (General/Interfaces/NetworkInterface, or the older General/NetworkInterfaceAddress) and for
// a <Security> section. A configuration that names no interface lets Cyclone choose one, and it
// prefers one that is not loopback: not confined. EHLC_DDS_SECURITY secures every domain ehlc
// makes (dds/security.h).
#pragma once

#include <string>
#include <vector>

namespace ehlc::io::dds {

struct Exposure {
  bool secured = false;                 ///< DDS Security: EHLC_DDS_SECURITY, or a <Security> section
  bool loopback = false;                ///< every interface the configuration names is loopback
  std::vector<std::string> interfaces;  ///< as named ("lo", "127.0.0.1", "eth0"); none: Cyclone's choice
  std::string source;                   ///< "the compiled-in loopback configuration", "CYCLONEDDS_URI"
  std::string unreadable;               ///< a configuration item that could not be read, and why
};

/// Of a CYCLONEDDS_URI value (empty: the compiled-in loopback configuration), with or without
/// EHLC_DDS_SECURITY set, for domain `domain` (a <Domain Id> of another id is not read; -1: any).
/// Element and attribute names are matched as Cyclone matches them, without regard to case; a
/// name given by prefix alone, or an interface through an environment variable, is not read as
/// loopback.
Exposure exposure_of(const std::string& uri, bool security_from_environment, int domain = -1);
/// Of this process's environment, for domain `domain`.
Exposure exposure_from_environment(int domain);

/// The warning a node gives at its start, with the fix; empty when it is secured or confined to
/// loopback.
std::string exposure_warning(const Exposure& e);

}  // namespace ehlc::io::dds
