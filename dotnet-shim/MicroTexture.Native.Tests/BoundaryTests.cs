// The P/Invoke boundary as .NET Framework (Rhino 7, and Rhino 8 in .NET Framework mode) sees it:
// structs the marshaller passes as they are, and native memory the garbage collector knows of.
using System;
using System.Collections.Generic;
using System.Linq;
using System.Reflection;
using System.Runtime.CompilerServices;
using System.Runtime.InteropServices;
using NUnit.Framework;

namespace MicroTexture.Native.Tests
{
    [TestFixture]
    public class BoundaryTests
    {
        /// <summary>Primitive types the runtime copies bit for bit (the documented blittable
        /// types; bool and char are not among them).</summary>
        private static readonly HashSet<Type> BlittablePrimitives = new HashSet<Type>
        {
            typeof(byte), typeof(sbyte), typeof(short), typeof(ushort), typeof(int), typeof(uint), typeof(long),
            typeof(ulong), typeof(float), typeof(double), typeof(IntPtr), typeof(UIntPtr),
        };

        /// <summary>Every struct that a DllImport of MicroTexture.Native takes or returns, by value
        /// or through a pointer (ref/out), with the structs nested in them.</summary>
        private static IEnumerable<Type> BoundaryStructs()
        {
            var found = new HashSet<Type>();
            var pending = new Stack<Type>(typeof(Capture).Assembly.GetTypes()
                .SelectMany(type => type.GetMethods(BindingFlags.Static | BindingFlags.NonPublic | BindingFlags.Public))
                .Where(method => method.GetCustomAttributes(typeof(DllImportAttribute), false).Length > 0)
                .SelectMany(method => method.GetParameters().Select(p => p.ParameterType).Append(method.ReturnType))
                .Select(type => type.IsByRef ? type.GetElementType() : type));
            while (pending.Count > 0)
            {
                Type type = pending.Pop();
                if (type.IsValueType && !type.IsEnum && !type.IsPrimitive && type != typeof(void) && found.Add(type))
                {
                    foreach (FieldInfo field in Fields(type))
                    {
                        pending.Push(field.FieldType);
                    }
                }
            }
            return found;
        }

        private static FieldInfo[] Fields(Type type) =>
            type.GetFields(BindingFlags.Instance | BindingFlags.Public | BindingFlags.NonPublic);

        [Test]
        public void EveryStructCrossingTheBoundaryIsBlittable()
        {
            List<Type> structs = BoundaryStructs().ToList();
            Assert.That(structs.Select(t => t.Name), Has.Member("NativeReconstructOptions").And.Member("NativeScanOptions")
                .And.Member("NativeExportOptions").And.Member("NativeTextureStatistics")
                .And.Member("NativeAnalysisOptions").And.Member("NativeAnalysisExportOptions").And.Member("NativeAnalysis"));
            var problems = new List<string>();
            foreach (Type type in structs)
            {
                if (!type.IsLayoutSequential)
                {
                    problems.Add(type.Name + " has no sequential layout");
                }
                foreach (FieldInfo field in Fields(type))
                {
                    var fixedBuffer = (FixedBufferAttribute)field.GetCustomAttributes(typeof(FixedBufferAttribute), false)
                        .FirstOrDefault();
                    Type stored = fixedBuffer != null ? fixedBuffer.ElementType : field.FieldType;
                    if (field.GetCustomAttributes(typeof(MarshalAsAttribute), false).Length > 0)
                    {
                        problems.Add(type.Name + "." + field.Name + " asks the marshaller to convert it (MarshalAs)");
                    }
                    if (!BlittablePrimitives.Contains(stored) && !structs.Contains(stored) && fixedBuffer == null)
                    {
                        problems.Add(type.Name + "." + field.Name + " is a " + stored.Name + ", which is not blittable");
                    }
                }
                // The runtime's own check: .NET Framework and .NET refuse to pin a non-blittable
                // struct ("Object contains non-primitive or non-blittable data"); Mono pins anything,
                // hence the field check above.
                try
                {
                    GCHandle.Alloc(Activator.CreateInstance(type), GCHandleType.Pinned).Free();
                }
                catch (ArgumentException error)
                {
                    problems.Add(type.Name + " cannot be pinned: " + error.Message);
                }
            }
            Assert.IsEmpty(problems, string.Join("\n", problems));
        }

        [Test]
        public void AbandonedReconstructionsAreCollectedByTheirNativeSize()
        {
            if (Type.GetType("Mono.Runtime") != null)
            {
                // Mono's GC.AddMemoryPressure does nothing (200 × 20 MB of pressure trigger no
                // collection): there, as in Rhino 7 for Mac, only Dispose frees native memory.
                Assert.Ignore("Mono ignores GC.AddMemoryPressure; run under .NET (dotnet test)");
            }
            // 100 captures and reconstructions of the sample, never disposed: ~19 MB of native
            // memory each, which only GC.AddMemoryPressure tells the collector about. Without it
            // the tiny managed wrappers would keep ~1.9 GB alive.
            long afterWarmUp = 0;
            for (int round = 0; round < 100; ++round)
            {
                Capture.Open(TestData.Sample).Reconstruct();
                if (round == 4)
                {
                    afterWarmUp = TestData.ResidentBytes();
                }
            }
            long growth = TestData.ResidentBytes() - afterWarmUp;
            Assert.Less(growth, 200L << 20, "resident memory grew by " + (growth >> 20) + " MiB over 95 rounds");
        }
    }
}
