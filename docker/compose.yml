# A broker and two touchless nodes meeting on it: node "left" plays the swipe scene, node
# "right" plays counting and serves both nodes' hands to its clients.
#   docker compose -f docker/compose.yml up --build
# then open http://127.0.0.1:6451/ (node right: both nodes' hands) or :6450 (node left).
services:
  broker:
    image: eclipse-mosquitto:2
    # Mosquitto 2 listens only on loopback without a configuration; this one listens on the
    # compose network, anonymous, for a first look. Give it users and TLS in production.
    command: sh -c 'printf "listener 1883\nallow_anonymous true\n" > /tmp/m.conf && exec mosquitto -c /tmp/m.conf'
  left:
    build: { context: .., dockerfile: docker/Dockerfile }
    command: ["--insecure", "--no-leap", "--source", "synth:swipe", "--mqtt", "mqtt://broker:1883", "--mqtt-node", "left"]
    ports: ["6450:6450"]
    depends_on: [broker]
  right:
    build: { context: .., dockerfile: docker/Dockerfile }
    command: ["--insecure", "--no-leap", "--source", "synth:counting", "--mqtt", "mqtt://broker:1883", "--mqtt-node", "right", "--mqtt-subscribe", "*"]
    ports: ["6451:6450"]
    depends_on: [broker]
