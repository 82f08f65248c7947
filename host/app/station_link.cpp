#include "station_link.h"

#include <mosquitto.h>

#include <charconv>
#include <chrono>
#include <thread>
#include <cstring>

#include <unistd.h>

namespace sb::app {

namespace {

constexpr const char* kKinds[] = {"profile", "station", "view", "scene"};
constexpr uint64_t kPayloadMax = uint64_t(16) << 20;  // a scene file's limit (SCENE_MAX_BYTES)

struct LibInit {
  LibInit() { mosquitto_lib_init(); }
  ~LibInit() { mosquitto_lib_cleanup(); }
};

}  // namespace

bool parse_broker_address(const std::string& text, std::string* host, int* port, std::string* error) {
  *port = 1883;
  std::string h = text, p;
  if (!text.empty() && text[0] == '[') {
    const size_t close = text.find(']');
    if (close == std::string::npos) {
      *error = "'" + text + "': an IPv6 address needs its closing ']'";
      return false;
    }
    h = text.substr(1, close - 1);
    if (close + 1 < text.size()) {
      if (text[close + 1] != ':') {
        *error = "'" + text + "': expected ':PORT' after ']'";
        return false;
      }
      p = text.substr(close + 2);
    }
  } else if (const size_t colon = text.rfind(':'); colon != std::string::npos) {
    h = text.substr(0, colon);
    p = text.substr(colon + 1);
  }
  if (h.empty()) {
    *error = "'" + text + "' names no broker host";
    return false;
  }
  if (!p.empty() || text.back() == ':') {
    int n = 0;
    auto [end, ec] = std::from_chars(p.data(), p.data() + p.size(), n);
    if (ec != std::errc() || end != p.data() + p.size() || n < 1 || n > 65535) {
      *error = "'" + text + "': the port must be a number from 1 to 65535";
      return false;
    }
    *port = n;
  }
  *host = h;
  return true;
}

std::unique_ptr<StationLink> StationLink::open(const std::string& address, const std::string& room, Role role,
                                               std::string* error) {
  static LibInit init;
  std::string host;
  int port = 0;
  if (!parse_broker_address(address, &host, &port, error)) return nullptr;
  std::unique_ptr<StationLink> link(new StationLink());
  link->role_ = role;
  link->prefix_ = "shadowbench/" + room + "/";
  const std::string id = std::string(role == Role::Lead ? "sb-lead-" : "sb-follow-") + std::to_string(::getpid()) +
                         "-" + std::to_string(reinterpret_cast<uintptr_t>(link.get()) & 0xffffff);
  link->mosq_ = mosquitto_new(id.c_str(), true, link.get());
  if (!link->mosq_) {
    *error = "MQTT: cannot create a client: " + std::string(std::strerror(errno));
    return nullptr;
  }
  mosquitto_connect_callback_set(link->mosq_, &StationLink::on_connect);
  mosquitto_disconnect_callback_set(link->mosq_, &StationLink::on_disconnect);
  mosquitto_message_callback_set(link->mosq_, &StationLink::on_message);
  mosquitto_publish_callback_set(link->mosq_, &StationLink::on_publish);
  mosquitto_reconnect_delay_set(link->mosq_, 1, 4, false);  // retry every 1 .. 4 s
  // An absent broker fails this first attempt; the loop thread keeps retrying.
  mosquitto_connect_async(link->mosq_, host.c_str(), port, 5);
  if (const int rc = mosquitto_loop_start(link->mosq_); rc != MOSQ_ERR_SUCCESS) {
    *error = "MQTT: cannot start the network thread: " + std::string(mosquitto_strerror(rc));
    return nullptr;
  }
  return link;
}

StationLink::~StationLink() {
  if (!mosq_) return;
  // A leader's last messages reach the broker before it says goodbye (at most 2 s).
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (connected_ && acked_.load() < sent_.load() && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  mosquitto_disconnect(mosq_);
  mosquitto_loop_stop(mosq_, true);
  mosquitto_destroy(mosq_);
}

void StationLink::on_connect(mosquitto* m, void* self, int rc) {
  auto* link = static_cast<StationLink*>(self);
  if (rc != 0) return;
  link->connected_ = true;
  ++link->connects_;
  if (link->role_ == Role::Follow) {
    const std::string topic = link->prefix_ + "#";
    mosquitto_subscribe(m, nullptr, topic.c_str(), 1);
  } else {
    link->resend_latest();  // what was published while the broker was away
  }
}

void StationLink::on_publish(mosquitto*, void* self, int) { ++static_cast<StationLink*>(self)->acked_; }

void StationLink::on_disconnect(mosquitto*, void* self, int) { static_cast<StationLink*>(self)->connected_ = false; }

void StationLink::on_message(mosquitto*, void* self, const mosquitto_message* m) {
  auto* link = static_cast<StationLink*>(self);
  if (!m || !m->topic || m->payloadlen < 0 || uint64_t(m->payloadlen) > kPayloadMax) return;
  const std::string topic = m->topic;
  if (topic.rfind(link->prefix_, 0) != 0) return;
  Message msg{topic.substr(link->prefix_.size()),
              std::string(static_cast<const char*>(m->payload), m->payload ? size_t(m->payloadlen) : 0)};
  bool known = false;
  for (const char* k : kKinds) known |= msg.what == k;
  if (!known) return;
  // A follower applies only the latest of each kind, so a newer one replaces the one
  // waiting: a leader sending faster than the follower draws holds at most one payload
  // of each kind here (4 x kPayloadMax), not a queue of them.
  std::lock_guard<std::mutex> lock(link->mutex_);
  bool replaced = false;
  for (Message& waiting : link->inbox_)
    if (waiting.what == msg.what) waiting.payload = std::move(msg.payload), replaced = true;
  if (!replaced) link->inbox_.push_back(std::move(msg));
  ++link->received_;
}

void StationLink::resend_latest() {
  std::vector<Message> latest;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    latest = latest_;
  }
  for (const Message& m : latest) {
    const std::string topic = prefix_ + m.what;
    if (mosquitto_publish(mosq_, nullptr, topic.c_str(), int(m.payload.size()), m.payload.data(), 1, true) ==
        MOSQ_ERR_SUCCESS)
      ++sent_;
  }
}

void StationLink::publish(const std::string& what, const std::string& payload) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    bool replaced = false;
    for (Message& m : latest_)
      if (m.what == what) m.payload = payload, replaced = true;
    if (!replaced) latest_.push_back({what, payload});
  }
  if (!connected_) return;  // sent on reconnection
  const std::string topic = prefix_ + what;
  if (mosquitto_publish(mosq_, nullptr, topic.c_str(), int(payload.size()), payload.data(), 1, true) == MOSQ_ERR_SUCCESS)
    ++sent_;
}

std::vector<StationLink::Message> StationLink::take() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<Message> out;
  out.swap(inbox_);
  return out;
}

}  // namespace sb::app
