// Everything a plugin needs: include this one header.
#pragma once

#include "abi.h"
#include "device.h"
#include "events.h"
#include "host.h"
#include "mode.h"
#include "object.h"
#include "params.h"
#include "plugin.h"
#include "query.h"
#include "shadow.h"
#include "sonifier.h"
