// Read MCAP files with Foxglove's own TypeScript reader (@mcap/core) and decode every protobuf
// message with protobufjs from the schema the file carries, as the Foxglove app does. Prints one
// JSON object per file: header, schemas, channels, per-topic counts and time ranges, metadata,
// and the first decoded message of each protobuf topic. Exits 1 when a file cannot be read.
// Usage: node read_mcap.mjs FILE.mcap...
import { open } from "node:fs/promises";
import { McapIndexedReader } from "@mcap/core";
import { decompress as zstdDecompress } from "fzstd";
import protobuf from "protobufjs";
import descriptor from "protobufjs/ext/descriptor/index.js";

class FileReadable {
  constructor(handle, size) {
    this.handle = handle;
    this.fileSize = size;
  }
  async size() {
    return this.fileSize;
  }
  async read(offset, length) {
    const buf = new Uint8Array(Number(length));
    await this.handle.read(buf, 0, Number(length), Number(offset));
    return buf;
  }
}

const decompressHandlers = {
  zstd: (data, size) => {
    const out = zstdDecompress(data, new Uint8Array(Number(size)));
    return out;
  },
};

function decoderFor(schema) {
  const set = descriptor.FileDescriptorSet.decode(schema.data);
  const root = protobuf.Root.fromDescriptor(set);
  return root.lookupType(schema.name);
}

async function readOne(path) {
  const handle = await open(path, "r");
  try {
    const { size } = await handle.stat();
    const reader = await McapIndexedReader.Initialize({
      readable: new FileReadable(handle, BigInt(size)),
      decompressHandlers,
    });
    const schemas = {};
    for (const [id, s] of reader.schemasById) schemas[id] = { name: s.name, encoding: s.encoding };
    const channels = {};
    const decoders = {};
    for (const [id, c] of reader.channelsById) {
      const s = reader.schemasById.get(c.schemaId);
      channels[c.topic] = { schema: s ? s.name : "", schemaEncoding: s ? s.encoding : "", messageEncoding: c.messageEncoding };
      if (c.messageEncoding === "protobuf") decoders[id] = decoderFor(s);
    }
    const topics = {};
    for await (const m of reader.readMessages()) {
      const c = reader.channelsById.get(m.channelId);
      const t = (topics[c.topic] ??= { count: 0, first: null, last: null, firstMessage: null });
      t.count += 1;
      t.first ??= m.logTime.toString();
      t.last = m.logTime.toString();
      const dec = decoders[m.channelId];
      if (dec) {
        const obj = dec.toObject(dec.decode(m.data), { longs: String, defaults: false });
        if (t.firstMessage === null) t.firstMessage = obj;
      }
    }
    const metadata = {};
    for await (const md of reader.readMetadata()) metadata[md.name] = Object.fromEntries(md.metadata);
    return {
      path,
      profile: reader.header.profile,
      library: reader.header.library,
      messageCount: reader.statistics ? Number(reader.statistics.messageCount) : null,
      schemas: Object.values(schemas),
      channels,
      topics,
      metadata,
    };
  } finally {
    await handle.close();
  }
}

const out = [];
let failed = false;
for (const path of process.argv.slice(2)) {
  try {
    out.push(await readOne(path));
  } catch (err) {
    failed = true;
    out.push({ path, error: String(err && err.stack ? err.stack : err) });
  }
}
// Byte fields (embedded meshes) are reported by their length.
process.stdout.write(JSON.stringify(out, (k, v) => (v instanceof Uint8Array ? { bytes: v.length } : v)));
process.exitCode = failed ? 1 : 0; // not process.exit(): it would cut a piped stdout at 64 kB
