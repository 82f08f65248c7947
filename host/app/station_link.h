// Several stations in one room: a leader's workbench publishes its workshop (profile,
// station, view, scene) to an MQTT broker and followers apply it. libmosquitto runs the
// network on its own thread (loop_start): publishing only queues, receiving queues for
// the main thread, and a lost broker is reconnected in the background, so a station
// without a broker works alone. Never used from the haptic thread.
// Topics: shadowbench/<room>/{profile,station,view,scene}, retained (docs/FORMATS.md).
// Thread: main, except the callbacks (libmosquitto's thread), which only touch the queue.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

struct mosquitto;
struct mosquitto_message;

namespace sb::app {

// "host", "host:port" or "[v6]:port" -> host and port (1883 by default); false with *error.
bool parse_broker_address(const std::string& text, std::string* host, int* port, std::string* error);

class StationLink {
 public:
  struct Message {
    std::string what;     // "profile", "station", "view" or "scene"
    std::string payload;  // JSON text
  };
  enum class Role { Lead, Follow };

  // Starts connecting (in the background). nullptr with *error only for a bad address
  // or a library failure; an absent broker is not an error (it is retried).
  static std::unique_ptr<StationLink> open(const std::string& address, const std::string& room, Role role,
                                           std::string* error);
  ~StationLink();
  StationLink(const StationLink&) = delete;
  StationLink& operator=(const StationLink&) = delete;

  // [main] Queues a retained message on shadowbench/<room>/<what>; never waits. While
  // the broker is away the latest of each kind is kept and sent on reconnection.
  void publish(const std::string& what, const std::string& payload);
  // [main] The latest message of each kind received since the last call (a newer one
  // replaces an older one of its kind that was not taken yet).
  std::vector<Message> take();
  bool connected() const { return connected_.load(); }
  uint64_t received() const { return received_.load(); }
  uint64_t connects() const { return connects_.load(); }

 private:
  StationLink() = default;
  static void on_connect(mosquitto*, void* self, int rc);
  static void on_disconnect(mosquitto*, void* self, int rc);
  static void on_message(mosquitto*, void* self, const mosquitto_message* m);
  static void on_publish(mosquitto*, void* self, int mid);
  void resend_latest();

  mosquitto* mosq_ = nullptr;
  Role role_ = Role::Follow;
  std::string prefix_;  // shadowbench/<room>/
  std::atomic<bool> connected_{false};
  std::atomic<uint64_t> received_{0}, connects_{0};
  std::atomic<uint64_t> sent_{0}, acked_{0};  // QoS 1 messages handed over and acknowledged
  std::mutex mutex_;  // guards inbox_ and latest_ (the network thread and main)
  std::vector<Message> inbox_;   // at most one of each kind
  std::vector<Message> latest_;  // the leader's last message of each kind
};

}  // namespace sb::app
