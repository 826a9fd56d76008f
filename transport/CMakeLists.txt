# The ZeroMQ transport (packet codec, publisher, subscriber) arrives with the render server.
