#include "common/dds_xml.h"

#include <expat.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <vector>

#include <fmt/format.h>

#include "common/error.h"

namespace skysep::dds {

namespace {

struct Scan {
  XML_Parser parser = nullptr;
  int depth = 0;
  bool root_ok = true;
  std::vector<long> domain_ends;  // byte offsets of each CycloneDDS/Domain's end tag
  bool in_domain = false;
  long security_line = 0;  // the first <Security> element's line, 0 none
};

// Element names without a namespace prefix ("CycloneDDS" or "x:CycloneDDS").
std::string Local(const XML_Char* name) {
  const char* colon = std::strrchr(name, ':');
  return colon ? colon + 1 : name;
}

void XMLCALL Start(void* data, const XML_Char* name, const XML_Char**) {
  auto* s = static_cast<Scan*>(data);
  const std::string n = Local(name);
  ++s->depth;
  if (s->depth == 1 && n != "CycloneDDS") s->root_ok = false;
  if (s->depth == 2 && n == "Domain") s->in_domain = true;
  if (n == "Security" && s->security_line == 0) {
    s->security_line = static_cast<long>(XML_GetCurrentLineNumber(s->parser));
  }
}

void XMLCALL End(void* data, const XML_Char* name) {
  auto* s = static_cast<Scan*>(data);
  if (s->depth == 2 && s->in_domain && Local(name) == "Domain") {
    s->domain_ends.push_back(static_cast<long>(XML_GetCurrentByteIndex(s->parser)));
    s->in_domain = false;
  }
  --s->depth;
}

// `xml` with every comment blanked (spaces, newlines kept, so offsets and lines hold): Cyclone's
// own parser accepts "--" inside a comment, which XML (and expat) does not.
std::string BlankComments(std::string xml) {
  for (size_t at = xml.find("<!--"); at != std::string::npos; at = xml.find("<!--", at)) {
    const size_t end = xml.find("-->", at + 4);
    const size_t stop = end == std::string::npos ? xml.size() : end + 3;
    for (size_t i = at; i < stop; ++i) {
      if (xml[i] != '\n') xml[i] = ' ';
    }
    at = stop;
  }
  return xml;
}

}  // namespace

std::string SecureDomainXml(const std::string& xml, const std::string& section,
                            const std::string& source) {
  std::unique_ptr<XML_ParserStruct, decltype(&XML_ParserFree)> parser(XML_ParserCreate(nullptr),
                                                                      &XML_ParserFree);
  if (!parser) throw Error(ErrorCode::kInternal, "cannot create an XML parser");
  Scan scan;
  scan.parser = parser.get();
  XML_SetUserData(parser.get(), &scan);
  XML_SetElementHandler(parser.get(), &Start, &End);
  const auto bad = [&](const std::string& why) {
    return Error(ErrorCode::kInvalidArgument, fmt::format("DDS Security: {}: {}", source, why));
  };
  const std::string blanked = BlankComments(xml);
  if (XML_Parse(parser.get(), blanked.data(), static_cast<int>(blanked.size()), /*isFinal=*/1) ==
      XML_STATUS_ERROR) {
    throw bad(fmt::format(
        "not well-formed XML at line {}, column {}: {}", XML_GetCurrentLineNumber(parser.get()),
        XML_GetCurrentColumnNumber(parser.get()), XML_ErrorString(XML_GetErrorCode(parser.get()))));
  }
  if (!scan.root_ok) throw bad("its root element is not <CycloneDDS>");
  if (scan.security_line > 0) {
    throw bad(
        fmt::format("it has its own <Security> element (line {}); skysep applies the run's "
                    "credentials itself: remove that element, or set transport.security = "
                    "off to run with the file as it is",
                    scan.security_line));
  }
  if (scan.domain_ends.empty())
    throw bad("it has no <Domain> element under <CycloneDDS> to secure");
  std::string out = xml;
  // From the last, so the earlier offsets hold.
  std::sort(scan.domain_ends.rbegin(), scan.domain_ends.rend());
  for (long at : scan.domain_ends) {
    if (at < 0 || static_cast<size_t>(at) > out.size())
      throw bad("a <Domain> end tag lies outside the file");
    out.insert(static_cast<size_t>(at), section);
  }
  return out;
}

}  // namespace skysep::dds
