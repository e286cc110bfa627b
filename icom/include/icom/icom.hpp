#pragma once
/// @file icom.hpp
/// @brief Everything of icom in one include.

#include "icom/domain.hpp"
#include "icom/endpoint_monitor.hpp"
#include "icom/error.hpp"
#include "icom/frame.hpp"
#include "icom/loan.hpp"
#include "icom/message_traits.hpp"
#include "icom/publisher.hpp"
#include "icom/puller.hpp"
#include "icom/pusher.hpp"
#include "icom/replier.hpp"
#include "icom/requester.hpp"
#include "icom/result.hpp"
#include "icom/sample.hpp"
#include "icom/statistics.hpp"
#include "icom/subscriber.hpp"
#include "icom/topic_options.hpp"
