// The run's DDS Security section put into a Cyclone DDS configuration, by a real XML parse
// (expat), so that security cannot silently stay off: comments, CDATA and text that merely
// contain "<Security" are not elements, and every <Domain> gets the section. Comments are read
// as Cyclone reads them ("--" inside one is accepted).
#pragma once

#include <string>

namespace skysep::dds {

// `xml` with `section` (a <Security> element) inserted at the end of every
// CycloneDDS/Domain element. `source` names the configuration in errors. Throws
// Error(kInvalidArgument) when the XML does not parse (with its line and column), when it
// already holds a <Security> element anywhere (with its line: skysep applies the run's own
// credentials, so a config that carries its own is refused unless transport.security = off),
// or when it has no CycloneDDS/Domain element to secure.
std::string SecureDomainXml(const std::string& xml, const std::string& section,
                            const std::string& source);

}  // namespace skysep::dds
