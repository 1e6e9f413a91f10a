"""Transports over real loopback sockets: TCP redial after a drop, udpin learning its peer."""

import asyncio

from gcs.link.transport import TcpTransport, UdpTransport


async def test_tcp_redials_after_the_server_drops_us():
    conns = []

    async def handler(reader, writer):
        conns.append(writer)
        writer.write(b"hello%d" % len(conns))
        await writer.drain()
        if len(conns) == 1:
            writer.close()  # drop the first connection at once

    server = await asyncio.start_server(handler, "127.0.0.1", 0)
    port = server.sockets[0].getsockname()[1]
    got = []
    reconnected = asyncio.Event()
    tr = TcpTransport("127.0.0.1", port)
    tr.on_reconnect = reconnected.set
    await tr.open(got.append)
    await asyncio.wait_for(reconnected.wait(), 5.0)
    for _ in range(50):
        if b"hello2" in b"".join(got):
            break
        await asyncio.sleep(0.02)
    assert tr.reconnects == 1 and tr.connected
    assert b"hello1" in b"".join(got) and b"hello2" in b"".join(got)
    await tr.close()
    server.close()
    await server.wait_closed()


async def test_udpin_learns_its_peer_and_answers_it():
    got = []
    listener = UdpTransport("127.0.0.1", 0, listen=True)
    await listener.open(got.append)
    port = listener._transport.get_extra_info("sockname")[1]
    listener.write(b"nobody yet")  # no peer: dropped, not raised
    assert listener.dropped_writes == 1
    back = []
    sender = UdpTransport("127.0.0.1", port, listen=False)
    await sender.open(back.append)
    sender.write(b"vehicle here")
    for _ in range(50):
        if got:
            break
        await asyncio.sleep(0.01)
    assert got == [b"vehicle here"] and listener.connected
    listener.write(b"gcs here")
    for _ in range(50):
        if back:
            break
        await asyncio.sleep(0.01)
    assert back == [b"gcs here"]
    await sender.close()
    await listener.close()
