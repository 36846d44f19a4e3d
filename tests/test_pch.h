// test_pch.h — the headers most test files include, precompiled once and used by every test
// executable when PARTSIM_TEST_PCH is on (tests/CMakeLists.txt), so that they are parsed once
// (docs/notes-app.md "CI time" has what that saves). A test file still includes what it uses
// itself; this list only makes that cheaper.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "scene/scene_spec.h"
#include "scene/world_builder.h"
#include "sim/world.h"
