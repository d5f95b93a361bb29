// The JavaScript baseline of bench/startup.sh: decodes every column of every parquet file under
// a directory with hyparquet (a pure-JavaScript parquet reader) and prints rows and files.
//   node bench/node/read_parquet_dir.mjs ../shared/data/lerobot-g1-pick-bottle/data
import { readdirSync, readFileSync, statSync } from 'node:fs'
import { join } from 'node:path'
import { parquetReadObjects } from 'hyparquet'

function parquetFiles(dir) {
  const out = []
  for (const name of readdirSync(dir).sort()) {
    const path = join(dir, name)
    if (statSync(path).isDirectory()) out.push(...parquetFiles(path))
    else if (name.endsWith('.parquet')) out.push(path)
  }
  return out
}

let rows = 0
const files = parquetFiles(process.argv[2])
for (const path of files) {
  const bytes = readFileSync(path)
  const file = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength)
  rows += (await parquetReadObjects({ file })).length
}
console.log(`${files.length} files, ${rows} rows`)
