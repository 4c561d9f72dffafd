#pragma once
// The live page (services/bridge/web/index.html), compiled into blf_bridge.

namespace blf::bridge {
extern const char* const kIndexHtml;
}
